#include "vk.h"
#include "error.h"

#include <fmt/core.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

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
  info.max_image_dimension = limits.maxImageDimension2D;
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
  return device;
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
    vkDestroyFence(device.device, device.fence, nullptr);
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

static uint32_t memory_type(const Device& device, uint32_t bits, VkMemoryPropertyFlags want) {
  for (uint32_t i = 0; i < device.memory.memoryTypeCount; ++i)
    if ((bits & (1u << i)) && (device.memory.memoryTypes[i].propertyFlags & want) == want) return i;
  throw Error(fmt::format("device {}: no memory type with properties {:#x}", device.info.name, want));
}

static VkDeviceMemory allocate(Device& device, VkMemoryRequirements req, VkMemoryPropertyFlags want, uint32_t& heap) {
  VkMemoryAllocateInfo info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  info.allocationSize = req.size;
  info.memoryTypeIndex = memory_type(device, req.memoryTypeBits, want);
  heap = device.memory.memoryTypes[info.memoryTypeIndex].heapIndex;
  uint64_t heap_size = device.memory.memoryHeaps[heap].size;
  if (device.heap_used[heap] + req.size > heap_size)
    throw Error(
        fmt::format("device memory: {:.1f} MiB more would exceed memory heap {} of {} ({:.1f} MiB, {:.1f} MiB "
                    "in use): use a smaller resolution, RSM or node buffer",
                    double(req.size) / (1 << 20), heap, device.info.name, double(heap_size) / (1 << 20),
                    double(device.heap_used[heap]) / (1 << 20)));
  VkDeviceMemory memory;
  VkResult result = vkAllocateMemory(device.device, &info, nullptr, &memory);
  if (result != VK_SUCCESS)
    throw Error(fmt::format("Vulkan: allocating {:.1f} MiB of device memory failed (VkResult {})",
                            double(req.size) / (1 << 20), int(result)));
  device.heap_used[heap] += req.size;
  return memory;
}

Buffer create_buffer(Device& device, VkDeviceSize size, bool host) {
  if (size > device.info.max_storage_buffer_range)
    throw Error(fmt::format("a buffer of {:.1f} MiB exceeds the device's maxStorageBufferRange ({:.1f} MiB)",
                            double(size) / (1 << 20), double(device.info.max_storage_buffer_range) / (1 << 20)));
  Buffer buffer;
  buffer.size = size;
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = size;
  info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
               VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
               VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT;
  VK_CHECK(vkCreateBuffer(device.device, &info, nullptr, &buffer.buffer));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device.device, buffer.buffer, &req);
  try {
    buffer.memory = allocate(device, req,
                             host ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                  : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT,
                             buffer.heap);
  } catch (...) {
    vkDestroyBuffer(device.device, buffer.buffer, nullptr);
    throw;
  }
  buffer.allocated = req.size;
  VK_CHECK(vkBindBufferMemory(device.device, buffer.buffer, buffer.memory, 0));
  if (host) VK_CHECK(vkMapMemory(device.device, buffer.memory, 0, size, 0, &buffer.data));
  return buffer;
}

void destroy_buffer(Device& device, Buffer& buffer) {
  if (buffer.buffer) vkDestroyBuffer(device.device, buffer.buffer, nullptr);
  if (buffer.memory) vkFreeMemory(device.device, buffer.memory, nullptr);
  device.heap_used[buffer.heap] -= buffer.allocated;
  buffer = Buffer{};
}

static bool is_depth(VkFormat format) { return format == VK_FORMAT_D32_SFLOAT; }

Image create_image(Device& device, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage) {
  if (width == 0 || height == 0 || width > device.info.max_image_dimension || height > device.info.max_image_dimension)
    throw Error(fmt::format("an image of {}x{} is outside the device's limit of 1..{} per side", width, height,
                            device.info.max_image_dimension));
  Image image;
  image.format = format, image.width = width, image.height = height;
  VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {width, height, 1};
  info.mipLevels = info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  VK_CHECK(vkCreateImage(device.device, &info, nullptr, &image.image));
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device.device, image.image, &req);
  try {
    image.memory = allocate(device, req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, image.heap);
  } catch (...) {
    vkDestroyImage(device.device, image.image, nullptr);
    throw;
  }
  image.allocated = req.size;
  VK_CHECK(vkBindImageMemory(device.device, image.image, image.memory, 0));
  VkImageAspectFlags aspect = is_depth(format) ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT;
  VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  view.image = image.image;
  view.viewType = VK_IMAGE_VIEW_TYPE_2D;
  view.format = format;
  view.subresourceRange = {aspect, 0, 1, 0, 1};
  VK_CHECK(vkCreateImageView(device.device, &view, nullptr, &image.view));

  // Move it to GENERAL once; it stays there.
  VkCommandBuffer cmd = begin_commands(device);
  VkImageMemoryBarrier2 barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
  barrier.srcStageMask = VK_PIPELINE_STAGE_2_NONE;
  barrier.dstStageMask = VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT;
  barrier.dstAccessMask = VK_ACCESS_2_MEMORY_READ_BIT | VK_ACCESS_2_MEMORY_WRITE_BIT;
  barrier.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  barrier.newLayout = VK_IMAGE_LAYOUT_GENERAL;
  barrier.srcQueueFamilyIndex = barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.image = image.image;
  barrier.subresourceRange = view.subresourceRange;
  VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
  dep.imageMemoryBarrierCount = 1;
  dep.pImageMemoryBarriers = &barrier;
  vkCmdPipelineBarrier2(cmd, &dep);
  submit_and_wait(device);
  return image;
}

void destroy_image(Device& device, Image& image) {
  if (image.view) vkDestroyImageView(device.device, image.view, nullptr);
  if (image.image) vkDestroyImage(device.device, image.image, nullptr);
  if (image.memory) vkFreeMemory(device.device, image.memory, nullptr);
  device.heap_used[image.heap] -= image.allocated;
  image = Image{};
}

std::string spirv_dir() {
  const char* dir = getenv("SLC_SPIRV_DIR");
  return dir && *dir ? dir : SLC_SPIRV_DIR;
}

static VkShaderModule load_shader(Device& device, const char* name) {
  std::string path = spirv_dir() + "/" + name + ".spv";
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  if (!file) throw Error(fmt::format("{}: SPIR-V not found (was the project built?)", path));
  std::vector<char> code(size_t(file.tellg()));
  file.seekg(0);
  file.read(code.data(), std::streamsize(code.size()));
  VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  info.codeSize = code.size();
  info.pCode = reinterpret_cast<const uint32_t*>(code.data());
  VkShaderModule module;
  VK_CHECK(vkCreateShaderModule(device.device, &info, nullptr, &module));
  return module;
}

static void create_layout(Device& device, Pipeline& pipeline, VkShaderStageFlags stages) {
  pipeline.stages = stages;
  std::vector<VkDescriptorSetLayoutBinding> bindings;
  for (uint32_t i = 0; i < pipeline.bindings.size(); ++i)
    bindings.push_back({i, pipeline.bindings[i], 1, stages, nullptr});
  VkDescriptorSetLayoutCreateInfo set{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  if (device.push_descriptor_set) set.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  set.bindingCount = uint32_t(bindings.size());
  set.pBindings = bindings.data();
  VK_CHECK(vkCreateDescriptorSetLayout(device.device, &set, nullptr, &pipeline.set_layout));
  VkPushConstantRange range{stages, 0, pipeline.push_size};
  VkPipelineLayoutCreateInfo layout{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  layout.setLayoutCount = 1;
  layout.pSetLayouts = &pipeline.set_layout;
  layout.pushConstantRangeCount = pipeline.push_size ? 1 : 0;
  layout.pPushConstantRanges = &range;
  VK_CHECK(vkCreatePipelineLayout(device.device, &layout, nullptr, &pipeline.layout));
}

struct Specialization {
  std::vector<VkSpecializationMapEntry> entries;
  VkSpecializationInfo info{};
  explicit Specialization(const SpecConstants& spec) {
    for (uint32_t i = 0; i < spec.size(); ++i) entries.push_back({i, i * 4, 4});
    info.mapEntryCount = uint32_t(entries.size());
    info.pMapEntries = entries.data();
    info.dataSize = spec.size() * 4;
    info.pData = spec.data();
  }
};

Pipeline create_compute_pipeline(Device& device, const char* shader, std::vector<VkDescriptorType> bindings,
                                 uint32_t push_size, const SpecConstants& spec, bool full_subgroups) {
  Pipeline pipeline;
  pipeline.bindings = std::move(bindings);
  pipeline.push_size = push_size;
  create_layout(device, pipeline, VK_SHADER_STAGE_COMPUTE_BIT);
  Specialization specialization(spec);
  VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  if (full_subgroups) info.stage.flags = VK_PIPELINE_SHADER_STAGE_CREATE_REQUIRE_FULL_SUBGROUPS_BIT;
  info.stage.module = load_shader(device, shader);
  info.stage.pName = "main";
  info.stage.pSpecializationInfo = &specialization.info;
  info.layout = pipeline.layout;
  VK_CHECK(vkCreateComputePipelines(device.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline.pipeline));
  set_name(device, VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline.pipeline), shader);
  vkDestroyShaderModule(device.device, info.stage.module, nullptr);
  return pipeline;
}

Pipeline create_graphics_pipeline(Device& device, const GraphicsState& state, std::vector<VkDescriptorType> bindings,
                                  uint32_t push_size, const SpecConstants& spec) {
  Pipeline pipeline;
  pipeline.bind_point = VK_PIPELINE_BIND_POINT_GRAPHICS;
  pipeline.bindings = std::move(bindings);
  pipeline.push_size = push_size;
  VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  if (state.geom) stages |= VK_SHADER_STAGE_GEOMETRY_BIT;
  create_layout(device, pipeline, stages);
  Specialization specialization(spec);

  std::vector<VkPipelineShaderStageCreateInfo> shader_stages;
  auto add_stage = [&](VkShaderStageFlagBits stage, const char* name) {
    if (!name) return;
    VkPipelineShaderStageCreateInfo s{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    s.stage = stage;
    s.module = load_shader(device, name);
    s.pName = "main";
    s.pSpecializationInfo = &specialization.info;
    shader_stages.push_back(s);
  };
  add_stage(VK_SHADER_STAGE_VERTEX_BIT, state.vert);
  add_stage(VK_SHADER_STAGE_GEOMETRY_BIT, state.geom);
  add_stage(VK_SHADER_STAGE_FRAGMENT_BIT, state.frag);

  VkVertexInputBindingDescription vertex_binding{0, state.vertex_stride, VK_VERTEX_INPUT_RATE_VERTEX};
  std::vector<VkVertexInputAttributeDescription> attributes;
  for (uint32_t i = 0; i < state.vertex_attributes; ++i)
    attributes.push_back({i, 0, VK_FORMAT_R32G32B32A32_SFLOAT, i * 16});
  VkPipelineVertexInputStateCreateInfo vertex_input{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  if (state.vertex_stride) {
    vertex_input.vertexBindingDescriptionCount = 1;
    vertex_input.pVertexBindingDescriptions = &vertex_binding;
    vertex_input.vertexAttributeDescriptionCount = uint32_t(attributes.size());
    vertex_input.pVertexAttributeDescriptions = attributes.data();
  }
  VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  viewport.viewportCount = viewport.scissorCount = 1;
  VkPipelineRasterizationConservativeStateCreateInfoEXT conservative{
      VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_CONSERVATIVE_STATE_CREATE_INFO_EXT};
  conservative.conservativeRasterizationMode = VK_CONSERVATIVE_RASTERIZATION_MODE_OVERESTIMATE_EXT;
  VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  raster.pNext = state.conservative ? &conservative : nullptr;
  raster.polygonMode = VK_POLYGON_MODE_FILL;
  raster.cullMode = state.cull;
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.lineWidth = 1;
  VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  depth.depthTestEnable = state.depth_test;
  depth.depthWriteEnable = state.depth_write;
  depth.depthCompareOp = VK_COMPARE_OP_LESS;
  std::vector<VkPipelineColorBlendAttachmentState> blend_attachments(state.color_formats.size());
  for (auto& b : blend_attachments) {
    b.colorWriteMask = 0xf;
    if (state.additive_blend) {
      b.blendEnable = VK_TRUE;
      b.srcColorBlendFactor = b.dstColorBlendFactor = b.srcAlphaBlendFactor = b.dstAlphaBlendFactor =
          VK_BLEND_FACTOR_ONE;
      b.colorBlendOp = b.alphaBlendOp = VK_BLEND_OP_ADD;
    }
  }
  VkPipelineColorBlendStateCreateInfo blend{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  blend.attachmentCount = uint32_t(blend_attachments.size());
  blend.pAttachments = blend_attachments.data();
  VkDynamicState dynamic_states[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dynamic.dynamicStateCount = 2;
  dynamic.pDynamicStates = dynamic_states;
  VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
  rendering.colorAttachmentCount = uint32_t(state.color_formats.size());
  rendering.pColorAttachmentFormats = state.color_formats.data();
  rendering.depthAttachmentFormat = state.depth_format;

  VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO, &rendering};
  info.stageCount = uint32_t(shader_stages.size());
  info.pStages = shader_stages.data();
  info.pVertexInputState = &vertex_input;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = pipeline.layout;
  VK_CHECK(vkCreateGraphicsPipelines(device.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline.pipeline));
  set_name(device, VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline.pipeline),
           fmt::format("{}{}{}", state.vert, state.geom ? std::string(" ") + state.geom : "",
                       " " + std::string(state.frag)));
  for (auto& s : shader_stages) vkDestroyShaderModule(device.device, s.module, nullptr);
  return pipeline;
}

void destroy_pipeline(Device& device, Pipeline& pipeline) {
  if (pipeline.pipeline) vkDestroyPipeline(device.device, pipeline.pipeline, nullptr);
  if (pipeline.layout) vkDestroyPipelineLayout(device.device, pipeline.layout, nullptr);
  if (pipeline.set_layout) vkDestroyDescriptorSetLayout(device.device, pipeline.set_layout, nullptr);
  pipeline = Pipeline{};
}

// A descriptor set for the command buffer being recorded (begin_commands frees them all): from the
// current pool, or the next one when it is full.
static VkDescriptorSet allocate_set(Device& device, VkDescriptorSetLayout layout) {
  for (;; ++device.descriptor_pool) {
    if (device.descriptor_pool == device.descriptor_pools.size()) {
      constexpr uint32_t kSets = 1024;
      VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSets * 8},
                                      {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, kSets * 2}};
      VkDescriptorPoolCreateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
      info.maxSets = kSets;
      info.poolSizeCount = 2;
      info.pPoolSizes = sizes;
      VkDescriptorPool pool;
      VK_CHECK(vkCreateDescriptorPool(device.device, &info, nullptr, &pool));
      device.descriptor_pools.push_back(pool);
    }
    VkDescriptorSetAllocateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    info.descriptorPool = device.descriptor_pools[device.descriptor_pool];
    info.descriptorSetCount = 1;
    info.pSetLayouts = &layout;
    VkDescriptorSet set;
    VkResult result = vkAllocateDescriptorSets(device.device, &info, &set);
    if (result == VK_SUCCESS) return set;
    if (result != VK_ERROR_OUT_OF_POOL_MEMORY && result != VK_ERROR_FRAGMENTED_POOL) VK_CHECK(result);
  }
}

void bind(Device& device, VkCommandBuffer cmd, const Pipeline& pipeline, std::initializer_list<Resource> resources,
          const void* push) {
  if (resources.size() != pipeline.bindings.size())
    throw Error(
        fmt::format("internal: pipeline takes {} resources, {} given", pipeline.bindings.size(), resources.size()));
  std::vector<VkDescriptorBufferInfo> buffers(resources.size());
  std::vector<VkDescriptorImageInfo> images(resources.size());
  std::vector<VkWriteDescriptorSet> writes;
  uint32_t i = 0;
  for (const Resource& r : resources) {
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstBinding = i;
    w.descriptorCount = 1;
    w.descriptorType = pipeline.bindings[i];
    if (r.buffer) {
      buffers[i] = {r.buffer->buffer, 0, VK_WHOLE_SIZE};
      w.pBufferInfo = &buffers[i];
    } else {
      images[i] = {VK_NULL_HANDLE, r.image->view, VK_IMAGE_LAYOUT_GENERAL};
      w.pImageInfo = &images[i];
    }
    writes.push_back(w);
    ++i;
  }
  vkCmdBindPipeline(cmd, pipeline.bind_point, pipeline.pipeline);
  if (!writes.empty() && device.push_descriptor_set) {
    device.push_descriptor_set(cmd, pipeline.bind_point, pipeline.layout, 0, uint32_t(writes.size()), writes.data());
  } else if (!writes.empty()) {
    VkDescriptorSet set = allocate_set(device, pipeline.set_layout);
    for (auto& w : writes) w.dstSet = set;
    vkUpdateDescriptorSets(device.device, uint32_t(writes.size()), writes.data(), 0, nullptr);
    vkCmdBindDescriptorSets(cmd, pipeline.bind_point, pipeline.layout, 0, 1, &set, 0, nullptr);
  }
  if (push && pipeline.push_size) {
    vkCmdPushConstants(cmd, pipeline.layout, pipeline.stages, 0, pipeline.push_size, push);
  }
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

void fill_buffer(VkCommandBuffer cmd, const Buffer& buffer, uint32_t value) {
  vkCmdFillBuffer(cmd, buffer.buffer, 0, VK_WHOLE_SIZE, value);
}

Buffer upload_buffer(Device& device, const void* data, VkDeviceSize size) {
  Buffer staging = create_buffer(device, size, true);
  memcpy(staging.data, data, size);
  Buffer buffer{};
  try {
    buffer = create_buffer(device, size);
    VkCommandBuffer cmd = begin_commands(device);
    copy_buffer(cmd, staging, buffer, size);
    submit_and_wait(device);
  } catch (...) {
    destroy_buffer(device, buffer);
    destroy_buffer(device, staging);
    throw;
  }
  destroy_buffer(device, staging);
  return buffer;
}

void copy_buffer(VkCommandBuffer cmd, const Buffer& from, const Buffer& to, VkDeviceSize size) {
  VkBufferCopy region{0, 0, size};
  vkCmdCopyBuffer(cmd, from.buffer, to.buffer, 1, &region);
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

GpuTimer create_timer(Device& device, uint32_t max_passes) {
  GpuTimer timer;
  timer.capacity = max_passes * 2;
  VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = timer.capacity;
  VK_CHECK(vkCreateQueryPool(device.device, &info, nullptr, &timer.pool));
  timer.device = &device;
  return timer;
}

void destroy_timer(Device& device, GpuTimer& timer) {
  if (timer.pool) vkDestroyQueryPool(device.device, timer.pool, nullptr);
  timer = GpuTimer{};
}

void timer_reset(VkCommandBuffer cmd, GpuTimer& timer) {
  vkCmdResetQueryPool(cmd, timer.pool, 0, timer.capacity);
  timer.passes.clear();
}

void timer_begin(VkCommandBuffer cmd, GpuTimer& timer, const std::string& name, bool copy) {
  if (timer.passes.size() * 2 >= timer.capacity) throw Error("internal: too many timed passes");
  // Full barriers after the begin stamp and before the end stamp. The stamps' own scopes should
  // suffice, but lavapipe takes a stamp only when its rasterizer flushes, after compute work that
  // came later has already run synchronously: without the barriers it booked a compute pass's
  // time to the next draw (the filter read 0 ms) and left ~200 ms of a 640x360 frame untimed.
  // With them the stamps cover the frame (sum of passes = host wall time within 1%).
  vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timer.pool, uint32_t(timer.passes.size() * 2));
  pass_barrier(cmd);
  timer.passes.push_back({name, copy ? PassOwner::Copy : timer.owner});
  if (timer.device && timer.device->begin_label) {
    VkDebugUtilsLabelEXT label{VK_STRUCTURE_TYPE_DEBUG_UTILS_LABEL_EXT};
    label.pLabelName = name.c_str();
    timer.device->begin_label(cmd, &label);
  }
}

void timer_end(VkCommandBuffer cmd, GpuTimer& timer) {
  if (timer.device && timer.device->end_label) timer.device->end_label(cmd);
  pass_barrier(cmd);  // see timer_begin
  vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, timer.pool, uint32_t(timer.passes.size() * 2 - 1));
}

std::vector<TimedPass> timer_read(Device& device, GpuTimer& timer) {
  std::vector<uint64_t> ticks(timer.passes.size() * 2);
  std::vector<TimedPass> times = timer.passes;
  if (ticks.empty()) return times;
  VK_CHECK(vkGetQueryPoolResults(device.device, timer.pool, 0, uint32_t(ticks.size()), ticks.size() * 8, ticks.data(),
                                 8, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  for (size_t i = 0; i < times.size(); ++i)
    times[i].ms = double(ticks[2 * i + 1] - ticks[2 * i]) * device.info.timestamp_period * 1e-6;
  return times;
}

}  // namespace slc
