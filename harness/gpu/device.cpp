// The instance, the device and its one queue: creation, loss and submits.
#include "vk.h"
#include "error.h"

#include <fmt/core.h>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace slc {

void vk_fail(const char* call, VkResult result, const char* file, int line) {
  const char* what = result == VK_ERROR_OUT_OF_DEVICE_MEMORY    ? "out of device memory"
                     : result == VK_ERROR_OUT_OF_HOST_MEMORY    ? "out of host memory"
                     : result == VK_ERROR_DEVICE_LOST           ? "the device was lost"
                     : result == VK_ERROR_INITIALIZATION_FAILED ? "initialization failed"
                     : result == VK_ERROR_FEATURE_NOT_PRESENT   ? "a required feature is missing"
                     : result == VK_ERROR_EXTENSION_NOT_PRESENT ? "a required extension is missing"
                                                                : "Vulkan error";
  std::string message = fmt::format("Vulkan: {} (VkResult {}) in {} at {}:{}", what, int(result), call, file, line);
  if (result == VK_ERROR_DEVICE_LOST) throw DeviceLost(message);
  throw Error(message);
}

static VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                     VkDebugUtilsMessageTypeFlagsEXT,
                                                     const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    fprintf(stderr, "validation: %s\n", data->pMessage);
    ++*static_cast<uint32_t*>(user);
  }
  return VK_FALSE;
}

static bool has_extension(VkPhysicalDevice physical, const char* name) {
  uint32_t count = 0;
  vkEnumerateDeviceExtensionProperties(physical, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> extensions(count);
  vkEnumerateDeviceExtensionProperties(physical, nullptr, &count, extensions.data());
  for (auto& e : extensions)
    if (strcmp(e.extensionName, name) == 0) return true;
  return false;
}

static DeviceInfo describe(VkPhysicalDevice physical, uint32_t index) {
  // Subgroup size control is core 1.3 and VK_EXT_subgroup_size_control before: the same structs.
  VkPhysicalDeviceProperties base;
  vkGetPhysicalDeviceProperties(physical, &base);
  bool size_control =
      base.apiVersion >= VK_API_VERSION_1_3 || has_extension(physical, VK_EXT_SUBGROUP_SIZE_CONTROL_EXTENSION_NAME);
  VkPhysicalDeviceSubgroupSizeControlProperties props13{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_PROPERTIES};
  VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES,
                                              size_control ? &props13 : nullptr};
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES, &subgroup};
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &driver};
  vkGetPhysicalDeviceProperties2(physical, &props);
  VkPhysicalDeviceFeatures features;
  vkGetPhysicalDeviceFeatures(physical, &features);
  VkPhysicalDeviceSubgroupSizeControlFeatures features13{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_FEATURES};
  VkPhysicalDeviceFeatures2 features2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2,
                                      size_control ? &features13 : nullptr};
  vkGetPhysicalDeviceFeatures2(physical, &features2);
  VkPhysicalDeviceMemoryProperties memory;
  vkGetPhysicalDeviceMemoryProperties(physical, &memory);

  const VkPhysicalDeviceLimits& limits = props.properties.limits;
  DeviceInfo info;
  info.index = index;
  info.name = props.properties.deviceName;
  switch (props.properties.deviceType) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      info.type = "discrete";
      break;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      info.type = "integrated";
      break;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      info.type = "cpu";
      break;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      info.type = "virtual";
      break;
    default:
      info.type = "other";
  }
  info.driver = fmt::format("{} {}", driver.driverName, driver.driverInfo);
  info.api_version = props.properties.apiVersion;
  info.timestamps = limits.timestampComputeAndGraphics;
  info.timestamp_period = limits.timestampPeriod;
  info.geometry_shader = features.geometryShader;
  info.fragment_atomics = features.fragmentStoresAndAtomics;
  info.conservative_raster = has_extension(physical, VK_EXT_CONSERVATIVE_RASTERIZATION_EXTENSION_NAME);
  info.push_descriptor = has_extension(physical, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
  info.shared_memory = limits.maxComputeSharedMemorySize;
  info.subgroup_size = subgroup.subgroupSize;
  info.max_subgroup_size = std::max(props13.maxSubgroupSize, subgroup.subgroupSize);
  info.subgroup_ballot = (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                         (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_BALLOT_BIT) &&
                         features13.computeFullSubgroups;
  // Every image here is a render target, so the framebuffer's limits bound it too (SwiftShader:
  // images to 16384, framebuffers to 8192).
  info.max_image_dimension =
      std::min({limits.maxImageDimension2D, limits.maxFramebufferWidth, limits.maxFramebufferHeight});
  info.max_storage_buffer_range = limits.maxStorageBufferRange;
  for (uint32_t i = 0; i < memory.memoryHeapCount; ++i)
    if (memory.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      info.device_local_bytes = std::max<uint64_t>(info.device_local_bytes, memory.memoryHeaps[i].size);
  return info;
}

static VkInstance create_instance(bool validation, Device* device) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "slcbench";
  app.apiVersion = VK_API_VERSION_1_3;
  std::vector<const char*> layers, extensions;
  if (validation) {
    uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> available(count);
    vkEnumerateInstanceLayerProperties(&count, available.data());
    bool found = false;
    for (auto& l : available) found |= strcmp(l.layerName, "VK_LAYER_KHRONOS_validation") == 0;
    if (!found)
      throw Error(
          "validation requested but VK_LAYER_KHRONOS_validation is not installed "
          "(Debian package vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
  }
  // Debug labels and names for captures (RenderDoc, Nsight) and the validation messenger.
  uint32_t count = 0;
  vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> available(count);
  vkEnumerateInstanceExtensionProperties(nullptr, &count, available.data());
  bool debug_utils = validation;  // the layer provides it
  for (auto& e : available) debug_utils |= strcmp(e.extensionName, VK_EXT_DEBUG_UTILS_EXTENSION_NAME) == 0;
  if (debug_utils) extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  info.pApplicationInfo = &app;
  info.enabledLayerCount = uint32_t(layers.size());
  info.ppEnabledLayerNames = layers.data();
  info.enabledExtensionCount = uint32_t(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  VkInstance instance;
  VkResult result = vkCreateInstance(&info, nullptr, &instance);
  if (result == VK_ERROR_INCOMPATIBLE_DRIVER || result == VK_ERROR_INITIALIZATION_FAILED)
    throw Error("no Vulkan 1.3 driver found (install mesa-vulkan-drivers for lavapipe, or a GPU driver)");
  VK_CHECK(result);
  if (debug_utils && device) {
    device->begin_label =
        (PFN_vkCmdBeginDebugUtilsLabelEXT)vkGetInstanceProcAddr(instance, "vkCmdBeginDebugUtilsLabelEXT");
    device->end_label = (PFN_vkCmdEndDebugUtilsLabelEXT)vkGetInstanceProcAddr(instance, "vkCmdEndDebugUtilsLabelEXT");
    device->set_object_name =
        (PFN_vkSetDebugUtilsObjectNameEXT)vkGetInstanceProcAddr(instance, "vkSetDebugUtilsObjectNameEXT");
  }
  if (validation && device) {
    device->validation_messages = new uint32_t(0);
    VkDebugUtilsMessengerCreateInfoEXT messenger{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    messenger.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger.messageType =
        VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT;
    messenger.pfnUserCallback = debug_callback;
    messenger.pUserData = device->validation_messages;
    auto create = (PFN_vkCreateDebugUtilsMessengerEXT)vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT");
    VK_CHECK(create(instance, &messenger, nullptr, &device->messenger));
  }
  return instance;
}

static std::vector<VkPhysicalDevice> physical_devices(VkInstance instance) {
  uint32_t count = 0;
  VK_CHECK(vkEnumeratePhysicalDevices(instance, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  VK_CHECK(vkEnumeratePhysicalDevices(instance, &count, devices.data()));
  return devices;
}

std::vector<DeviceInfo> list_devices() {
  VkInstance instance = create_instance(false, nullptr);
  std::vector<DeviceInfo> infos;
  auto devices = physical_devices(instance);
  for (uint32_t i = 0; i < devices.size(); ++i) infos.push_back(describe(devices[i], i));
  vkDestroyInstance(instance, nullptr);
  return infos;
}

Device create_device(const std::string& selector, bool validation) {
  const char* env = getenv("SLC_VALIDATION");
  validation |= env && strcmp(env, "1") == 0;
  Device device;
  device.validation = validation;
  device.instance = create_instance(validation, &device);
  auto devices = physical_devices(device.instance);
  if (devices.empty()) throw Error("no Vulkan device found (install mesa-vulkan-drivers for lavapipe)");

  std::vector<DeviceInfo> infos;
  for (uint32_t i = 0; i < devices.size(); ++i) infos.push_back(describe(devices[i], i));
  int chosen = -1;
  if (selector.empty()) {
    for (auto& i : infos)
      if (chosen < 0 && i.type == "discrete") chosen = int(i.index);
    for (auto& i : infos)
      if (chosen < 0 && i.name.find("llvmpipe") != std::string::npos) chosen = int(i.index);
    if (chosen < 0) chosen = 0;
  } else if (selector.find_first_not_of("0123456789") == std::string::npos) {
    chosen = atoi(selector.c_str());
    if (chosen >= int(infos.size()))
      throw Error(fmt::format("--device: {}: no such device index (there are {}; see `slcbench devices`)", selector,
                              infos.size()));
  } else {
    for (auto& i : infos)
      if (chosen < 0 && i.name.find(selector) != std::string::npos) chosen = int(i.index);
    if (chosen < 0)
      throw Error(fmt::format("--device: {}: no device name contains it (see `slcbench devices`)", selector));
  }
  device.physical = devices[chosen];
  device.info = infos[chosen];
  // Vulkan 1.3, or 1.2 with the two extensions of 1.3 that the passes need (subgroup size control, a
  // third, only for the ballot list path). A capture layer that cannot record buffer device addresses
  // (RenderDoc 1.24 on a device without bufferDeviceAddressCaptureReplay, as lavapipe and SwiftShader)
  // hides that feature, which 1.3 requires, and so reports 1.2: this lets `--capture` run there.
  const char* kCore13[] = {VK_KHR_DYNAMIC_RENDERING_EXTENSION_NAME, VK_KHR_SYNCHRONIZATION_2_EXTENSION_NAME};
  bool core13 = device.info.api_version >= VK_API_VERSION_1_3;
  if (!core13) {
    std::string missing;
    for (const char* e : kCore13)
      if (!has_extension(device.physical, e)) missing += (missing.empty() ? "" : ", ") + std::string(e);
    if (device.info.api_version < VK_API_VERSION_1_2 || !missing.empty())
      throw Error(fmt::format("device {}: Vulkan 1.3 is required (or 1.2 with {} and {}){}", device.info.name,
                              kCore13[0], kCore13[1], missing.empty() ? "" : "; it lacks " + missing));
  }
  if (!device.info.timestamps)
    throw Error(fmt::format("device {}: timestamps on graphics and compute queues are required", device.info.name));
  vkGetPhysicalDeviceMemoryProperties(device.physical, &device.memory);

  uint32_t family_count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device.physical, &family_count, nullptr);
  std::vector<VkQueueFamilyProperties> families(family_count);
  vkGetPhysicalDeviceQueueFamilyProperties(device.physical, &family_count, families.data());
  device.family = UINT32_MAX;
  for (uint32_t i = 0; i < family_count && device.family == UINT32_MAX; ++i)
    if ((families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT))
      device.family = i;
  if (device.family == UINT32_MAX) throw Error(fmt::format("device {}: no graphics+compute queue", device.info.name));

  VkPhysicalDeviceFeatures2 supported{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  vkGetPhysicalDeviceFeatures2(device.physical, &supported);
  VkPhysicalDeviceVulkan13Features features13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
  features13.dynamicRendering = VK_TRUE;
  features13.synchronization2 = VK_TRUE;
  features13.computeFullSubgroups = device.info.subgroup_ballot;
  // Vulkan 1.2: the same three features through their extensions' structs.
  VkPhysicalDeviceSubgroupSizeControlFeatures size_control{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_FEATURES};
  size_control.computeFullSubgroups = device.info.subgroup_ballot;
  VkPhysicalDeviceSynchronization2Features sync2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SYNCHRONIZATION_2_FEATURES,
                                                 device.info.subgroup_ballot ? &size_control : nullptr, VK_TRUE};
  VkPhysicalDeviceDynamicRenderingFeatures rendering{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES,
                                                     &sync2, VK_TRUE};
  VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2,
                                     core13 ? (void*)&features13 : (void*)&rendering};
  features.features.geometryShader = supported.features.geometryShader;
  features.features.fragmentStoresAndAtomics = supported.features.fragmentStoresAndAtomics;

  const char* sets = getenv("SLC_DESCRIPTOR_SETS");
  bool push = device.info.push_descriptor && !(sets && strcmp(sets, "1") == 0);
  std::vector<const char*> extensions;
  if (!core13) extensions.insert(extensions.end(), std::begin(kCore13), std::end(kCore13));
  if (!core13 && device.info.subgroup_ballot) extensions.push_back(VK_EXT_SUBGROUP_SIZE_CONTROL_EXTENSION_NAME);
  if (push) extensions.push_back(VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
  if (device.info.conservative_raster) extensions.push_back(VK_EXT_CONSERVATIVE_RASTERIZATION_EXTENSION_NAME);
  device.conservative_raster = device.info.conservative_raster;

  float priority = 1;
  VkDeviceQueueCreateInfo queue{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue.queueFamilyIndex = device.family;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;
  VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &features};
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue;
  info.enabledExtensionCount = uint32_t(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  VK_CHECK(vkCreateDevice(device.physical, &info, nullptr, &device.device));
  vkGetDeviceQueue(device.device, device.family, 0, &device.queue);
  if (push)
    device.push_descriptor_set =
        (PFN_vkCmdPushDescriptorSetKHR)vkGetDeviceProcAddr(device.device, "vkCmdPushDescriptorSetKHR");

  VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool.queueFamilyIndex = device.family;
  VK_CHECK(vkCreateCommandPool(device.device, &pool, nullptr, &device.pool));
  VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  alloc.commandPool = device.pool;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VK_CHECK(vkAllocateCommandBuffers(device.device, &alloc, &device.cmd));
  VkFenceCreateInfo fence{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VK_CHECK(vkCreateFence(device.device, &fence, nullptr, &device.fence));
  reset_pipeline_cache(device);
  return device;
}

void reset_pipeline_cache(Device& device) {
  if (device.pipeline_owners)
    throw Error(
        fmt::format("{} pipelines still have owners: the device's pipelines cannot go", device.pipeline_owners));
  free_pipelines(device);
  if (device.pipeline_cache) vkDestroyPipelineCache(device.device, device.pipeline_cache, nullptr);
  VkPipelineCacheCreateInfo cache{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
  VK_CHECK(vkCreatePipelineCache(device.device, &cache, nullptr, &device.pipeline_cache));
}

void recreate_device(Device& device) {
  std::string same = std::to_string(device.info.index);
  bool validation = device.validation;
  uint32_t messages = device.validation_messages ? *device.validation_messages : 0;
  destroy_device(device);
  device = create_device(same, validation);
  if (device.validation_messages) *device.validation_messages += messages;  // a test's count goes on
}

void destroy_device(Device& device) {
  if (device.device) {
    vkDeviceWaitIdle(device.device);
    free_pipelines(device);
    vkDestroyFence(device.device, device.fence, nullptr);
    vkDestroyPipelineCache(device.device, device.pipeline_cache, nullptr);
    for (VkDescriptorPool p : device.descriptor_pools) vkDestroyDescriptorPool(device.device, p, nullptr);
    vkDestroyCommandPool(device.device, device.pool, nullptr);
    vkDestroyDevice(device.device, nullptr);
  }
  if (device.messenger) {
    auto destroy =
        (PFN_vkDestroyDebugUtilsMessengerEXT)vkGetInstanceProcAddr(device.instance, "vkDestroyDebugUtilsMessengerEXT");
    destroy(device.instance, device.messenger, nullptr);
  }
  if (device.instance) vkDestroyInstance(device.instance, nullptr);
  delete device.validation_messages;
  device = Device{};
}

void set_name(Device& device, VkObjectType type, uint64_t handle, const std::string& name) {
  if (!device.set_object_name) return;
  VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
  info.objectType = type;
  info.objectHandle = handle;
  info.pObjectName = name.c_str();
  VK_CHECK(device.set_object_name(device.device, &info));
}

void pass_barrier(VkCommandBuffer cmd) {
  VkMemoryBarrier2 barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
  barrier.srcStageMask = barrier.dstStageMask = VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT;
  barrier.srcAccessMask = VK_ACCESS_2_MEMORY_WRITE_BIT;
  barrier.dstAccessMask = VK_ACCESS_2_MEMORY_READ_BIT | VK_ACCESS_2_MEMORY_WRITE_BIT;
  VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dep.memoryBarrierCount = 1;
  dep.pMemoryBarriers = &barrier;
  vkCmdPipelineBarrier2(cmd, &dep);
}

VkCommandBuffer begin_commands(Device& device) {
  VK_CHECK(vkResetCommandBuffer(device.cmd, 0));
  for (VkDescriptorPool p : device.descriptor_pools) VK_CHECK(vkResetDescriptorPool(device.device, p, 0));
  device.descriptor_pool = 0;
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  VK_CHECK(vkBeginCommandBuffer(device.cmd, &begin));
  return device.cmd;
}

void submit_and_wait(Device& device) {
  VK_CHECK(vkEndCommandBuffer(device.cmd));
  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &device.cmd;
  ++device.submits;
  if (device.lost)
    vk_fail("vkQueueSubmit (injected: SLC_INJECT_DEVICE_LOST)", VK_ERROR_DEVICE_LOST, __FILE__, __LINE__);
  VK_CHECK(vkQueueSubmit(device.queue, 1, &submit, device.fence));
  VK_CHECK(vkWaitForFences(device.device, 1, &device.fence, VK_TRUE, UINT64_MAX));
  VK_CHECK(vkResetFences(device.device, 1, &device.fence));
}

void flush_commands(Device& device) {
  submit_and_wait(device);
  begin_commands(device);
}
}  // namespace slc
