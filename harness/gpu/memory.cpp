// Device memory: buffers and images, with a budget per memory heap.
#include "vk.h"
#include "error.h"

#include <fmt/core.h>
#include <cstring>

namespace slc {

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

Buffer create_buffer(Device& device, const std::string& name, VkDeviceSize size, bool host) {
  if (size > device.info.max_storage_buffer_range)
    throw Error(fmt::format("{}: a buffer of {:.1f} MiB exceeds the device's maxStorageBufferRange ({:.1f} MiB)", name,
                            double(size) / (1 << 20), double(device.info.max_storage_buffer_range) / (1 << 20)));
  Buffer buffer;
  buffer.device = &device, ++device.objects;
  buffer.size = size;
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = size;
  info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
               VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
               VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_INDEX_BUFFER_BIT;
  VK_CHECK(vkCreateBuffer(device.device, &info, nullptr, &buffer.buffer));
  set_name(device, VK_OBJECT_TYPE_BUFFER, uint64_t(buffer.buffer), name);
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device.device, buffer.buffer, &req);
  buffer.memory = allocate(device, req,
                           host ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT,
                           buffer.heap);
  buffer.allocated = req.size;
  VK_CHECK(vkBindBufferMemory(device.device, buffer.buffer, buffer.memory, 0));
  if (host) VK_CHECK(vkMapMemory(device.device, buffer.memory, 0, size, 0, &buffer.data));
  return buffer;
}

void free_buffer(BufferObjects& buffer) {
  if (!buffer.device) return;
  Device& device = *buffer.device;
  if (buffer.buffer) vkDestroyBuffer(device.device, buffer.buffer, nullptr);
  if (buffer.memory) vkFreeMemory(device.device, buffer.memory, nullptr);
  device.heap_used[buffer.heap] -= buffer.allocated;
  --device.objects;
  buffer = BufferObjects{};
}

static bool is_depth(VkFormat format) { return format == VK_FORMAT_D32_SFLOAT; }

Image create_image(Device& device, const std::string& name, uint32_t width, uint32_t height, VkFormat format,
                   VkImageUsageFlags usage) {
  if (width == 0 || height == 0 || width > device.info.max_image_dimension || height > device.info.max_image_dimension)
    throw Error(fmt::format("{}: an image of {}x{} is outside the device's limit of 1..{} per side", name, width,
                            height, device.info.max_image_dimension));
  Image image;
  image.device = &device, ++device.objects;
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
  set_name(device, VK_OBJECT_TYPE_IMAGE, uint64_t(image.image), name);
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device.device, image.image, &req);
  image.memory = allocate(device, req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, image.heap);
  image.allocated = req.size;
  VK_CHECK(vkBindImageMemory(device.device, image.image, image.memory, 0));
  VkImageAspectFlags aspect = is_depth(format) ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT;
  VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  view.image = image.image;
  view.viewType = VK_IMAGE_VIEW_TYPE_2D;
  view.format = format;
  view.subresourceRange = {aspect, 0, 1, 0, 1};
  VK_CHECK(vkCreateImageView(device.device, &view, nullptr, &image.view));
  set_name(device, VK_OBJECT_TYPE_IMAGE_VIEW, uint64_t(image.view), name);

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

void free_image(ImageObjects& image) {
  if (!image.device) return;
  Device& device = *image.device;
  if (image.view) vkDestroyImageView(device.device, image.view, nullptr);
  if (image.image) vkDestroyImage(device.device, image.image, nullptr);
  if (image.memory) vkFreeMemory(device.device, image.memory, nullptr);
  device.heap_used[image.heap] -= image.allocated;
  --device.objects;
  image = ImageObjects{};
}

void fill_buffer(VkCommandBuffer cmd, const Buffer& buffer, uint32_t value) {
  vkCmdFillBuffer(cmd, buffer.buffer, 0, VK_WHOLE_SIZE, value);
}

Buffer upload_buffer(Device& device, const std::string& name, const void* data, VkDeviceSize size) {
  Buffer staging = create_buffer(device, name + ".staging", size, true);
  memcpy(staging.data, data, size);
  Buffer buffer = create_buffer(device, name, size);
  VkCommandBuffer cmd = begin_commands(device);
  copy_buffer(cmd, staging, buffer, size);
  submit_and_wait(device);
  return buffer;
}

void copy_buffer(VkCommandBuffer cmd, const Buffer& from, const Buffer& to, VkDeviceSize size) {
  VkBufferCopy region{0, 0, size};
  vkCmdCopyBuffer(cmd, from.buffer, to.buffer, 1, &region);
}
}  // namespace slc
