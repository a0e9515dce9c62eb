// Thin helpers over raw Vulkan: one device, one queue; buffers, images, pipelines and timers are
// plain structs held by move-only owners that free them (device.cpp, memory.cpp, pipeline.cpp,
// spirv.cpp, timer.cpp).
#pragma once
#include <vulkan/vulkan.h>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#define VK_CHECK(call)                                                           \
  do {                                                                           \
    VkResult result_ = (call);                                                   \
    if (result_ != VK_SUCCESS) slc::vk_fail(#call, result_, __FILE__, __LINE__); \
  } while (0)

namespace slc {

[[noreturn]] void vk_fail(const char* call, VkResult result, const char* file, int line);

// The features of a physical device that matter to the backends.
struct DeviceInfo {
  uint32_t index = 0;
  std::string name, type, driver;
  uint32_t api_version = 0;
  bool timestamps = false, geometry_shader = false, conservative_raster = false;
  bool push_descriptor = false, fragment_atomics = false;
  bool subgroup_ballot = false;  // in compute shaders, with full subgroups (computeFullSubgroups)
  uint32_t shared_memory = 0, subgroup_size = 0, max_subgroup_size = 0, max_image_dimension = 0;
  uint64_t max_storage_buffer_range = 0, device_local_bytes = 0;
  float timestamp_period = 1;  // ns per tick
};

struct Device;
struct PipelineObjects {
  VkPipeline pipeline = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineBindPoint bind_point = VK_PIPELINE_BIND_POINT_COMPUTE;
  std::string name;                        // its shaders', as in captures
  std::vector<VkDescriptorType> bindings;  // set 0, binding i: as its shaders declare them
  uint32_t push_size = 0;
  VkShaderStageFlags stages = 0;  // of the layout's descriptors and push constants
  Device* device = nullptr;       // of an owner: the device counts it; the device's memo holds the objects
};

struct Device {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t family = 0;
  VkCommandPool pool = VK_NULL_HANDLE;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  // A pipeline cache in memory only: a driver that caches (SwiftShader) compiles a shader once for
  // the pipelines that share it.
  VkPipelineCache pipeline_cache = VK_NULL_HANDLE;
  // Every pipeline made, by what it is made from (pipeline.cpp), for the device's life or until
  // reset_pipeline_cache: owners share them. lavapipe's pipeline cache keeps nothing, so each
  // render compiled the same front-end pipelines again (half of a small test render's time).
  std::map<std::string, PipelineObjects> pipelines;
  uint32_t pipeline_owners = 0;  // live Pipeline owners: reset_pipeline_cache needs none
  VkPhysicalDeviceMemoryProperties memory{};
  DeviceInfo info;
  bool conservative_raster = false;         // VK_EXT_conservative_rasterization enabled
  uint32_t* validation_messages = nullptr;  // counted by the debug callback; tests require 0
  // Descriptors are pushed (VK_KHR_push_descriptor) where the device has it and SLC_DESCRIPTOR_SETS
  // is not 1; otherwise bind() writes ordinary sets from these pools, reset with the command buffer.
  PFN_vkCmdPushDescriptorSetKHR push_descriptor_set = nullptr;
  std::vector<VkDescriptorPool> descriptor_pools;
  size_t descriptor_pool = 0;  // the pool bind() allocates from now
  // VK_EXT_debug_utils: passes labelled by the timer's names, pipelines named by their shaders,
  // buffers and images by the names create_buffer / create_image take.
  PFN_vkCmdBeginDebugUtilsLabelEXT begin_label = nullptr;
  PFN_vkCmdEndDebugUtilsLabelEXT end_label = nullptr;
  PFN_vkSetDebugUtilsObjectNameEXT set_object_name = nullptr;
  // Bytes allocated per memory heap, so a request beyond a heap fails with a clear message
  // before the driver is asked.
  uint64_t heap_used[VK_MAX_MEMORY_HEAPS] = {};
  uint32_t objects = 0;     // live buffers, images, pipelines and timers: none once their owners are gone
  uint64_t submits = 0;     // by submit_and_wait
  bool lost = false;        // a fault for tests: every submit reports VK_ERROR_DEVICE_LOST
  bool validation = false;  // as created, to create it again (recreate_device)
};

std::vector<DeviceInfo> list_devices();
// SELECTOR: "" (prefer a discrete GPU, else lavapipe), a device index, or a name substring.
// VALIDATION: enable the Khronos validation layer (also on when SLC_VALIDATION=1).
Device create_device(const std::string& selector, bool validation);
void destroy_device(Device& device);
// Empties the pipeline cache and destroys the pipelines made (none may have an owner left): a sweep
// does so between configurations, whose pipelines differ.
void reset_pipeline_cache(Device& device);
// Destroys the pipelines made (pipeline.cpp), owners or not: reset_pipeline_cache and destroy_device.
void free_pipelines(Device& device);
// Names HANDLE (of TYPE) NAME in captures and validation messages, where VK_EXT_debug_utils is on.
void set_name(Device& device, VkObjectType type, uint64_t handle, const std::string& name);
// A lost device (VK_ERROR_DEVICE_LOST) can only be destroyed: this makes the same device anew.
void recreate_device(Device& device);
// What vk_fail throws for VK_ERROR_DEVICE_LOST: the device must be created again.
struct DeviceLost : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The owner of T's Vulkan objects, move-only: FREE releases them (nothing for a T that holds
// none) when the owner is destroyed or another value is moved into it, so an object whose
// construction throws midway frees what its members took. Their device must outlive them.
template <class T, void (*Free)(T&)>
struct Unique : T {
  Unique() = default;
  Unique(Unique&& other) noexcept : T(std::move(other)) { other.T::operator=(T{}); }
  Unique& operator=(Unique&& other) noexcept {
    if (this != &other) {
      Free(*this);
      T::operator=(std::move(other));
      other.T::operator=(T{});
    }
    return *this;
  }
  ~Unique() { Free(*this); }
};

struct BufferObjects {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  void* data = nullptr;  // mapped when host visible
  VkDeviceSize size = 0;
  VkDeviceSize allocated = 0;  // of memory, in heap
  uint32_t heap = 0;
  Device* device = nullptr;  // that frees them
};
void free_buffer(BufferObjects& buffer);
using Buffer = Unique<BufferObjects, free_buffer>;
// Storage buffer (plus transfer, indirect, vertex and index use); HOST makes it mapped and coherent.
// NAME: its debug name in captures and validation messages ("gbuf_pos", "clustered.starts").
Buffer create_buffer(Device& device, const std::string& name, VkDeviceSize size, bool host = false);
// A device-local buffer holding SIZE bytes of DATA, copied through a staging buffer (waits).
Buffer upload_buffer(Device& device, const std::string& name, const void* data, VkDeviceSize size);

struct ImageObjects {
  VkImage image = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkFormat format = VK_FORMAT_UNDEFINED;
  uint32_t width = 0, height = 0;
  VkDeviceSize allocated = 0;  // of memory, in heap
  uint32_t heap = 0;
  Device* device = nullptr;
};
void free_image(ImageObjects& image);
using Image = Unique<ImageObjects, free_image>;
// Every image lives in VK_IMAGE_LAYOUT_GENERAL: attachments are also read as storage images.
Image create_image(Device& device, const std::string& name, uint32_t width, uint32_t height, VkFormat format,
                   VkImageUsageFlags usage);

void free_pipeline(PipelineObjects& pipeline);
using Pipeline = Unique<PipelineObjects, free_pipeline>;

// The folder of the shaders' SPIR-V: $SLC_SPIRV_DIR (a relocated copy, scripts/device-bundle), else the build's.
std::string spirv_dir();

// Specialization constants: constant_id i takes values[i].
using SpecConstants = std::vector<uint32_t>;

// What a shader module declares, read from its SPIR-V (spirv.cpp): its stage, the descriptor type
// of each binding of set 0 (VK_DESCRIPTOR_TYPE_MAX_ENUM where it declares none) and the size of its
// push constant block (0: none). Throws slc::Error naming NAME on what the helpers do not bind
// (sets other than 0, descriptor arrays, uniform buffers, samplers).
struct ShaderLayout {
  VkShaderStageFlagBits stage = VK_SHADER_STAGE_COMPUTE_BIT;
  std::vector<VkDescriptorType> bindings;
  uint32_t push_size = 0;
};
ShaderLayout reflect_spirv(const std::vector<uint32_t>& code, const std::string& name);
// The SPIR-V of shader NAME (as create_compute_pipeline takes it) from spirv_dir().
std::vector<uint32_t> read_spirv(const std::string& name);

// Pipelines take their descriptor layout from their shaders' SPIR-V, the bindings of all stages
// merged; PUSH_SIZE, the C++ struct's size, must be the shaders' push constant block's.
// FULL_SUBGROUPS: every subgroup of a group is full (the device needs info.subgroup_ballot).
Pipeline create_compute_pipeline(Device& device, const char* shader, uint32_t push_size, const SpecConstants& spec = {},
                                 bool full_subgroups = false);

struct GraphicsState {
  const char* vert = nullptr;
  const char* geom = nullptr;  // optional
  const char* frag = nullptr;
  std::vector<VkFormat> color_formats;
  VkFormat depth_format = VK_FORMAT_UNDEFINED;
  bool depth_test = false, depth_write = false;
  VkCullModeFlags cull = VK_CULL_MODE_NONE;
  bool additive_blend = false;
  bool conservative = false;   // VK_EXT_conservative_rasterization overestimate
  uint32_t vertex_stride = 0;  // 0: no vertex input; else vec4 attributes at 0, 16, ...
  uint32_t vertex_attributes = 0;
};
Pipeline create_graphics_pipeline(Device& device, const GraphicsState& state, uint32_t push_size,
                                  const SpecConstants& spec = {});

// A descriptor: a buffer or a storage image, in binding order. bind() throws slc::Error naming the
// pipeline and binding where the resources given are not what its shaders declare.
struct Resource {
  const Buffer* buffer = nullptr;
  const Image* image = nullptr;
  Resource(const Buffer& b) : buffer(&b) {}
  Resource(const Image& i) : image(&i) {}
};
void bind(Device& device, VkCommandBuffer cmd, const Pipeline& pipeline, std::initializer_list<Resource> resources,
          const void* push = nullptr);
inline uint32_t groups(uint32_t n, uint32_t size) { return (n + size - 1) / size; }

// Every pass reads what the previous ones wrote: one full memory barrier between passes.
void pass_barrier(VkCommandBuffer cmd);
void fill_buffer(VkCommandBuffer cmd, const Buffer& buffer, uint32_t value);
void copy_buffer(VkCommandBuffer cmd, const Buffer& from, const Buffer& to, VkDeviceSize size);

VkCommandBuffer begin_commands(Device& device);
void submit_and_wait(Device& device);
// Submits what was recorded so far, waits, and begins DEVICE's command buffer again (the same
// handle): a long pass split into bounded submits.
void flush_commands(Device& device);

// GPU timestamps around named passes, read after the frame.
// Whose GPU time a timed pass is: the front end's, the backend's own, or a copy the backend makes
// of its result into the front end's buffer (timed as a pass of its own, outside the backend's time).
enum class PassOwner { Frontend, Backend, Copy };
struct TimedPass {
  std::string name;
  PassOwner owner = PassOwner::Frontend;
  double ms = 0;
};
struct TimerObjects {
  VkQueryPool pool = VK_NULL_HANDLE;
  std::vector<TimedPass> passes;          // begun since the reset
  PassOwner owner = PassOwner::Frontend;  // of the passes begun now: render_frame hands the timer over
  uint32_t capacity = 0;
  Device* device = nullptr;  // that frees it; for its debug labels
};
void free_timer(TimerObjects& timer);
using GpuTimer = Unique<TimerObjects, free_timer>;
// Enough for a frame whose backend works in many batches (clustered at interleave 1).
constexpr uint32_t kFrameTimedPasses = 4096;
GpuTimer create_timer(Device& device, uint32_t max_passes);
// Frees TIMER now, before its owner goes (what its destructor would do).
void timer_reset(VkCommandBuffer cmd, GpuTimer& timer);
// A pass of timer.owner; COPY: the backend's copy of its result (PassOwner::Copy).
void timer_begin(VkCommandBuffer cmd, GpuTimer& timer, const std::string& name, bool copy = false);
void timer_end(VkCommandBuffer cmd, GpuTimer& timer);
// Each pass of the last frame, in order, with its owner and milliseconds.
std::vector<TimedPass> timer_read(Device& device, GpuTimer& timer);

}  // namespace slc
