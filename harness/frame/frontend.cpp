#include "frontend.h"
#include "error.h"

#include <cmath>
#include <array>
#include <cstring>
#include <numeric>
#include <fmt/core.h>
#include <glm/gtc/matrix_transform.hpp>

namespace slc {

struct RasterPush {
  glm::mat4 view_proj;
  glm::vec4 eye, forward;
};

// Every buffer and image of the front end, for memory accounting.
template <class F>
static auto buffers(F& f) {  // F: Frontend or const Frontend
  return std::array{&f.frame,          &f.vertices, &f.materials, &f.candidates,  &f.vpls,          &f.counts,
                    &f.compact_groups, &f.bounds,   &f.spheres,   &f.samples,     &f.shading,       &f.stats,
                    &f.floor_counts,   &f.direct,   &f.indirect,  &f.final_image, &f.vertex_staging};
}
template <class F>
static auto images(F& f) {
  return std::array{&f.gbuf_pos, &f.gbuf_normal, &f.gbuf_depth, &f.rsm_pos, &f.rsm_normal, &f.rsm_depth};
}

static float scene_extent(const Scene& scene) { return glm::length(scene.bounds_max - scene.bounds_min) * 1.001f; }

void check_settings(const FrameSettings& s) {
  if (s.width <= 0 || s.height <= 0)
    throw Error(fmt::format("--resolution: {}x{}: must be positive", s.width, s.height));
  if (s.rsm <= 0) throw Error(fmt::format("--rsm: {}: must be positive", s.rsm));
  if (s.interleave < 1) throw Error(fmt::format("--interleave: {}: must be >= 1", s.interleave));
  if (!(s.delta > 0) || !std::isfinite(s.delta)) throw Error(fmt::format("--error-bound: {}: must be > 0", s.delta));
  if (!(s.dmin > 0) || !std::isfinite(s.dmin)) throw Error(fmt::format("--dmin: {}: must be > 0", s.dmin));
}

// The resolve filter's groups: 16 x 16 pixels where their window's apron (depth, normal, light:
// 28 bytes a texel) fits in shared memory, else 8 x 8.
static uint64_t apron_bytes(const FrameSettings& s, uint64_t side) {
  return (side + s.interleave - 1) * (side + s.interleave - 1) * 28;
}
static uint32_t resolve_group_side(const DeviceInfo& limits, const FrameSettings& s) {
  return apron_bytes(s, 16) <= limits.shared_memory ? 16 : 8;
}

void check_device_limits(const DeviceInfo& limits, const FrameSettings& s, const Effects& effects) {
  if (apron_bytes(s, resolve_group_side(limits, s)) > limits.shared_memory)
    throw Error(
        fmt::format("--interleave: {}: the resolve filter's {} x {} window needs {} bytes of shared memory, "
                    "device {} has {}",
                    s.interleave, s.interleave, s.interleave, apron_bytes(s, 8), limits.name, limits.shared_memory));
  if (uint32_t(std::max(s.width, s.height)) > limits.max_image_dimension)
    throw Error(fmt::format("--resolution: {}x{}: over the device's largest image side ({})", s.width, s.height,
                            limits.max_image_dimension));
  if (uint32_t(s.rsm) > limits.max_image_dimension)
    throw Error(fmt::format("--rsm: {}: over the device's largest image side ({})", s.rsm, limits.max_image_dimension));
  uint64_t max_vpls = vpl_slots(s, effects);
  uint64_t vpl_bytes = max_vpls * sizeof(gpu::Vpl);
  if (vpl_bytes > limits.max_storage_buffer_range)
    throw Error(fmt::format(
        "--rsm: {}: up to {} VPLs need {:.1f} MiB, over the device's maxStorageBufferRange ({:.1f} MiB)", s.rsm,
        max_vpls, double(vpl_bytes) / (1 << 20), double(limits.max_storage_buffer_range) / (1 << 20)));
}

Frontend create_frontend(Device& device, const Scene& scene, const FrameSettings& s, const Effects& effects) {
  check_settings(s);
  if (scene.vertices.empty()) throw Error(fmt::format("{}: the scene has no triangles", scene.path));
  check_device_limits(device.info, s, effects);
  uint32_t resolve_side = resolve_group_side(device.info, s);

  Frontend f;
  f.device = &device;
  f.settings = s;
  f.effects = effects;
  uint32_t n = uint32_t(s.interleave), w = uint32_t(s.width), h = uint32_t(s.height), rsm = uint32_t(s.rsm);
  uint32_t lobes = uint32_t(effects.diffuse) + uint32_t(effects.glossy);
  f.layout = frame_layout(s, effects);

  // A failed allocation frees the ones before it (their owners go with f): a sweep goes on.
  VkImageUsageFlags attachment = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_STORAGE_BIT;
  f.gbuf_pos = create_image(device, "gbuf_pos", w, h, VK_FORMAT_R32G32B32A32_SFLOAT, attachment);
  f.gbuf_normal = create_image(device, "gbuf_normal", w, h, VK_FORMAT_R32G32B32A32_SFLOAT, attachment);
  f.gbuf_depth =
      create_image(device, "gbuf_depth", w, h, VK_FORMAT_D32_SFLOAT, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT);
  f.rsm_pos = create_image(device, "rsm_pos", rsm, rsm, VK_FORMAT_R32G32B32A32_SFLOAT, attachment);
  f.rsm_normal = create_image(device, "rsm_normal", rsm, rsm, VK_FORMAT_R32G32B32A32_SFLOAT, attachment);
  f.rsm_depth =
      create_image(device, "rsm_depth", rsm, rsm, VK_FORMAT_D32_SFLOAT, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT);

  std::vector<gpu::Material> materials;
  for (auto& m : scene.materials) materials.push_back({glm::vec4(m.diffuse, m.alpha), glm::vec4(m.f0, float(m.ndf))});
  f.vertex_count = uint32_t(scene.vertices.size());
  f.vertices = upload_buffer(device, "vertices", scene.vertices.data(), scene.vertices.size() * sizeof(Vertex));
  f.materials = upload_buffer(device, "materials", materials.data(), materials.size() * sizeof(gpu::Material));

  VkDeviceSize slots = f.layout.vpl_slots,
               shading_pixels = VkDeviceSize(f.layout.shading_width) * f.layout.shading_height;
  f.frame = create_buffer(device, "frame", sizeof(gpu::FrameData), true);
  if (lobes > 0) f.candidates = create_buffer(device, "candidates", slots * sizeof(gpu::Vpl));
  f.vpls = create_buffer(device, "vpls", slots * sizeof(gpu::Vpl));
  f.bounds = create_buffer(device, "bounds", slots * sizeof(gpu::VplBounds));
  f.spheres = create_buffer(device, "spheres", slots * sizeof(glm::vec4));
  f.counts = create_buffer(device, "counts", (SLC_COUNT_SUBSETS + n * n + 1) * sizeof(uint32_t), true);
  if (lobes > 0)
    f.compact_groups =
        create_buffer(device, "compact_groups", groups(uint32_t(slots), SLC_COMPACT_THREADS) * sizeof(uint32_t));
  f.samples = create_buffer(device, "samples", shading_pixels * sizeof(gpu::GSample));
  f.shading = create_buffer(device, "shading", shading_pixels * 16);
  f.stats = create_buffer(device, "stats", shading_pixels * sizeof(glm::uvec4), true);
  f.floor_counts = create_buffer(device, "floor_counts", shading_pixels * sizeof(glm::uvec2), true);
  f.direct = create_buffer(device, "direct", VkDeviceSize(w) * h * 16, true);
  f.indirect = create_buffer(device, "indirect", VkDeviceSize(w) * h * 16, true);
  f.final_image = create_buffer(device, "final_image", VkDeviceSize(w) * h * 16, true);

  GraphicsState raster;
  raster.vert = "raster.vert";
  raster.frag = "raster.frag";
  raster.color_formats = {VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT};
  raster.depth_format = VK_FORMAT_D32_SFLOAT;
  raster.depth_test = raster.depth_write = true;
  raster.vertex_stride = sizeof(Vertex);
  raster.vertex_attributes = 2;
  f.raster = create_graphics_pipeline(device, raster, sizeof(RasterPush));
  f.pipelines.push_back("raster");
  // Only the passes of the run's effects get pipelines: no VPL passes without a VPL lobe, no
  // spheroid setup without the glossy lobe (GLOSSY_ON = 0 compiles it out), no direct light.
  if (lobes > 0) {
    std::string kinds = std::string(effects.diffuse ? "diffuse" : "") + (effects.diffuse && effects.glossy ? "+" : "") +
                        (effects.glossy ? "glossy" : "");
    f.generate = create_compute_pipeline(device, "vpl_generate.comp", 0, {effects.diffuse, effects.glossy});
    f.compact_count = create_compute_pipeline(device, "vpl_compact.comp", 0, {0});
    f.compact_scan = create_compute_pipeline(device, "vpl_compact_scan.comp", 0);
    f.compact_scatter = create_compute_pipeline(device, "vpl_compact.comp", 0, {1});
    f.vpl_bounds = create_compute_pipeline(device, "vpl_bounds.comp", 0, {effects.glossy});
    f.vpl_floor = create_compute_pipeline(device, "vpl_floor.comp", 0);
    f.pipelines.insert(f.pipelines.end(),
                       {"vpl_generate:" + kinds, "vpl_compact",
                        effects.glossy ? "vpl_bounds:sphere+spheroid" : "vpl_bounds:sphere", "vpl_floor"});
  }
  f.interleave = create_compute_pipeline(device, "gbuffer_interleave.comp", 0);
  f.resolve_side = resolve_side;
  f.resolve = create_compute_pipeline(device, "indirect_resolve.comp", 0, {resolve_side, uint32_t(s.interleave)});
  f.pipelines.insert(f.pipelines.end(), {"interleave", "resolve"});
  if (effects.direct) {
    f.direct_light = create_compute_pipeline(device, "direct_light.comp", 0);
    f.pipelines.push_back("direct_light");
  }

  set_frame(f, scene, s.seed);
  return f;
}

// Vulkan clip space: y down, depth in [0, 1] (GLM_FORCE_DEPTH_ZERO_TO_ONE).
static glm::mat4 projection(float fovy, float aspect, float near, float far) {
  glm::mat4 p = glm::perspective(fovy, aspect, near, far);
  p[1][1] = -p[1][1];
  return p;
}

FrameLayout frame_layout(const FrameSettings& s, const Effects& effects) {
  FrameLayout l;
  uint32_t n = uint32_t(s.interleave);
  l.interleave = n;
  l.sub_width = (uint32_t(s.width) + n - 1) / n;
  l.sub_height = (uint32_t(s.height) + n - 1) / n;
  l.shading_width = l.sub_width * n;
  l.shading_height = l.sub_height * n;
  l.vpl_slots = uint32_t(vpl_slots(s, effects));
  l.glossy = effects.glossy;
  return l;
}

void set_frame(Frontend& f, const Scene& scene, uint32_t seed) {
  f.data = frame_data(scene, f.settings, f.layout, seed);
  f.camera_forward = glm::normalize(scene.camera.target - scene.camera.origin);
  memcpy(f.frame.data, &f.data, sizeof(f.data));
}

gpu::FrameData frame_data(const Scene& scene, const FrameSettings& s, const FrameLayout& layout, uint32_t seed) {
  gpu::FrameData d{};
  const Camera& c = scene.camera;
  float aspect = float(s.width) / float(s.height);
  float fov = glm::radians(c.fov_deg);  // along the smaller image axis
  float fovy = aspect >= 1 ? fov : 2 * std::atan(std::tan(fov / 2) / aspect);
  d.view = glm::lookAt(c.origin, c.target, c.up);
  d.view_proj = projection(fovy, aspect, c.near, c.far) * d.view;
  d.proj = glm::vec4(std::tan(fovy / 2) * aspect, std::tan(fovy / 2), c.near, c.far);
  d.eye = glm::vec4(c.origin, 0);

  const SpotLight& l = scene.light;
  float extent = scene_extent(scene);
  glm::vec3 up = std::abs(l.direction.y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
  float reach = glm::length(l.position - 0.5f * (scene.bounds_min + scene.bounds_max)) + extent;
  float cutoff = glm::radians(l.cutoff_deg);
  d.light_view_proj =
      projection(2 * cutoff, 1, reach * 1e-5f, reach) * glm::lookAt(l.position, l.position + l.direction, up);
  d.light_pos = glm::vec4(l.position, std::tan(cutoff));
  d.light_dir = glm::vec4(l.direction, 0);
  d.light_intensity = glm::vec4(l.intensity, 0);
  d.spot = glm::vec4(glm::radians(l.beam_deg), cutoff, 0, 0);
  d.culling = glm::vec4(s.delta, s.dmin, extent, 0);
  d.screen = glm::uvec4(s.width, s.height, s.interleave, s.rsm);
  d.shading = glm::uvec4(layout.shading_width, layout.shading_height, layout.sub_width, layout.sub_height);
  d.vpl =
      glm::uvec4(layout.vpl_slots, seed, (s.fixed_range ? SLC_FLAG_FIXED_RANGE : 0) | s.bounds << SLC_FLAG_BOUNDS_SHIFT,
                 subset_generator(layout.interleave * layout.interleave));
  return d;
}

void set_vertices(Frontend& f, const std::vector<Vertex>& vertices) {
  if (vertices.size() != f.vertex_count)
    throw Error(fmt::format("internal: {} posed vertices for {} uploaded ones", vertices.size(), f.vertex_count));
  VkDeviceSize size = vertices.size() * sizeof(Vertex);
  if (!f.vertex_staging.buffer)
    f.vertex_staging = create_buffer(*f.device, "vertex_staging", size, true);  // once, then reused
  memcpy(f.vertex_staging.data, vertices.data(), size);
  f.vertices_pending = true;
}

static void rasterize(VkCommandBuffer cmd, Frontend& f, const Image& pos, const Image& normal, const Image& depth,
                      const RasterPush& push) {
  VkRenderingAttachmentInfo colors[2] = {{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO},
                                         {VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO}};
  const Image* images[2] = {&pos, &normal};
  for (int i = 0; i < 2; ++i) {
    colors[i].imageView = images[i]->view;
    colors[i].imageLayout = VK_IMAGE_LAYOUT_GENERAL;
    colors[i].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    colors[i].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  }
  VkRenderingAttachmentInfo depth_attachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
  depth_attachment.imageView = depth.view;
  depth_attachment.imageLayout = VK_IMAGE_LAYOUT_GENERAL;
  depth_attachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  depth_attachment.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  depth_attachment.clearValue.depthStencil = {1.0f, 0};
  VkRenderingInfo info{VK_STRUCTURE_TYPE_RENDERING_INFO};
  info.renderArea = {{0, 0}, {pos.width, pos.height}};
  info.layerCount = 1;
  info.colorAttachmentCount = 2;
  info.pColorAttachments = colors;
  info.pDepthAttachment = &depth_attachment;
  vkCmdBeginRendering(cmd, &info);
  VkViewport viewport{0, 0, float(pos.width), float(pos.height), 0, 1};
  VkRect2D scissor{{0, 0}, {pos.width, pos.height}};
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
  bind(*f.device, cmd, f.raster, {}, &push);
  VkDeviceSize offset = 0;
  vkCmdBindVertexBuffers(cmd, 0, 1, &f.vertices.buffer, &offset);
  vkCmdDraw(cmd, f.vertex_count, 1, 0, 0);
  vkCmdEndRendering(cmd);
}

void record_front(VkCommandBuffer cmd, Frontend& f, GpuTimer& timer) {
  Device& d = *f.device;
  const FrameLayout& l = f.layout;
  uint32_t rsm = uint32_t(f.settings.rsm);
  fill_buffer(cmd, f.counts, 0);
  if (f.vertices_pending) {
    timer_begin(cmd, timer, "upload");
    copy_buffer(cmd, f.vertex_staging, f.vertices, f.vertex_staging.size);
    timer_end(cmd, timer);
    f.vertices_pending = false;
  }
  pass_barrier(cmd);

  timer_begin(cmd, timer, "gbuffer");
  rasterize(cmd, f, f.gbuf_pos, f.gbuf_normal, f.gbuf_depth,
            {f.data.view_proj, glm::vec4(glm::vec3(f.data.eye), 0), glm::vec4(f.camera_forward, 0)});
  timer_end(cmd, timer);
  bool vpls = f.generate.pipeline != VK_NULL_HANDLE;
  if (vpls || f.effects.direct) {  // the RSM makes the VPLs and is the spot's shadow map
    timer_begin(cmd, timer, "rsm");
    rasterize(cmd, f, f.rsm_pos, f.rsm_normal, f.rsm_depth,
              {f.data.light_view_proj, glm::vec4(glm::vec3(f.data.light_pos), 1), f.data.light_dir});
    timer_end(cmd, timer);
  }
  pass_barrier(cmd);

  if (vpls) {
    timer_begin(cmd, timer, "vpl_generate");
    uint32_t subsets = l.interleave * l.interleave, padded = (rsm + subsets - 1) / subsets * subsets;  // whole runs
    bind(d, cmd, f.generate, {f.frame, f.rsm_pos, f.rsm_normal, f.materials, f.candidates, f.counts});
    vkCmdDispatch(cmd, groups(padded, SLC_GROUP_2D), groups(rsm, SLC_GROUP_2D), 1);
    pass_barrier(cmd);
    uint32_t compact_groups = groups(l.vpl_slots, SLC_COMPACT_THREADS);
    bind(d, cmd, f.compact_count, {f.frame, f.candidates, f.vpls, f.counts, f.compact_groups});
    vkCmdDispatch(cmd, compact_groups, 1, 1);
    pass_barrier(cmd);
    bind(d, cmd, f.compact_scan, {f.frame, f.counts, f.compact_groups});
    vkCmdDispatch(cmd, 1, 1, 1);
    pass_barrier(cmd);
    bind(d, cmd, f.compact_scatter, {f.frame, f.candidates, f.vpls, f.counts, f.compact_groups});
    vkCmdDispatch(cmd, compact_groups, 1, 1);
    timer_end(cmd, timer);
    pass_barrier(cmd);

    timer_begin(cmd, timer, "vpl_bounds");
    bind(d, cmd, f.vpl_bounds, {f.frame, f.vpls, f.counts, f.bounds, f.spheres});
    vkCmdDispatch(cmd, groups(l.vpl_slots, SLC_GROUP_1D), 1, 1);
    timer_end(cmd, timer);
  }
  timer_begin(cmd, timer, "interleave");
  bind(d, cmd, f.interleave, {f.frame, f.gbuf_pos, f.gbuf_normal, f.samples});
  vkCmdDispatch(cmd, groups(l.shading_width, SLC_GROUP_2D), groups(l.shading_height, SLC_GROUP_2D), 1);
  timer_end(cmd, timer);
  if (f.effects.direct) {
    timer_begin(cmd, timer, "direct");
    bind(d, cmd, f.direct_light, {f.frame, f.gbuf_pos, f.gbuf_normal, f.rsm_pos, f.materials, f.direct});
    vkCmdDispatch(cmd, groups(f.settings.width, SLC_GROUP_2D), groups(f.settings.height, SLC_GROUP_2D), 1);
    timer_end(cmd, timer);
  } else {
    fill_buffer(cmd, f.direct, 0);
  }
  pass_barrier(cmd);
}

void record_floor(VkCommandBuffer cmd, Frontend& f, GpuTimer& timer) {
  if (!f.vpl_floor.pipeline) return fill_buffer(cmd, f.floor_counts, 0);  // no VPLs
  timer_begin(cmd, timer, "vpl_floor");
  bind(*f.device, cmd, f.vpl_floor, {f.frame, f.samples, f.vpls, f.bounds, f.counts, f.floor_counts});
  uint32_t n = f.layout.interleave;  // groups of 8 x 8 pixels of one sub-image
  vkCmdDispatch(cmd, groups(f.layout.sub_width, SLC_GROUP_2D) * n, groups(f.layout.sub_height, SLC_GROUP_2D) * n, 1);
  timer_end(cmd, timer);
}

void record_resolve(VkCommandBuffer cmd, Frontend& f, GpuTimer& timer) {
  pass_barrier(cmd);
  timer_begin(cmd, timer, "resolve");
  bind(*f.device, cmd, f.resolve, {f.frame, f.samples, f.shading, f.direct, f.indirect, f.final_image});
  vkCmdDispatch(cmd, groups(f.settings.width, f.resolve_side), groups(f.settings.height, f.resolve_side), 1);
  timer_end(cmd, timer);
  pass_barrier(cmd);
}

FrameInputs frame_inputs(const Frontend& f) {
  return {f.frame, f.samples, f.materials, f.vpls, f.bounds, f.spheres, f.counts, f.shading, f.stats};
}

VplCounts read_counts(const Frontend& f) {
  const uint32_t* c = static_cast<const uint32_t*>(f.counts.data);
  return {c[0], c[1], c[2], c[3]};
}

std::vector<uint32_t> read_subset_firsts(const Frontend& f) {
  const uint32_t* c = static_cast<const uint32_t*>(f.counts.data) + SLC_COUNT_SUBSETS;
  return std::vector<uint32_t>(c, c + f.layout.interleave * f.layout.interleave + 1);
}

uint64_t vpl_slots(const FrameSettings& s, const Effects& effects) {
  uint64_t lobes = std::max(int(effects.diffuse) + int(effects.glossy), 1);
  uint64_t subsets = uint64_t(s.interleave) * s.interleave,
           padded = (uint64_t(s.rsm) + subsets - 1) / subsets * subsets;
  return lobes * padded * uint64_t(s.rsm);
}

uint32_t subset_generator(uint32_t subsets) {
  double golden = subsets / 1.6180339887498949;
  for (uint32_t d = 0; d <= subsets; ++d)  // the nearest coprime integer; 1 always is
    for (uint32_t g : {uint32_t(std::lround(golden)) - d, uint32_t(std::lround(golden)) + d})
      if (g >= 1 && g < std::max(subsets, 2u) && std::gcd(g, subsets) == 1) return g;
  return 1;
}

template <class T>
static std::vector<T> read_back(const Frontend& f, const Buffer& b, size_t count) {
  Device& d = *f.device;
  Buffer staging = create_buffer(d, "read_back", std::max<VkDeviceSize>(count * sizeof(T), 16), true);
  VkCommandBuffer cmd = begin_commands(d);
  if (count) copy_buffer(cmd, b, staging, count * sizeof(T));
  submit_and_wait(d);
  const T* p = static_cast<const T*>(staging.data);
  return std::vector<T>(p, p + count);
}

std::vector<gpu::Vpl> read_vpls(const Frontend& f) { return read_back<gpu::Vpl>(f, f.vpls, read_counts(f).vpls); }
std::vector<gpu::VplBounds> read_bounds(const Frontend& f) {
  return read_back<gpu::VplBounds>(f, f.bounds, read_counts(f).vpls);
}

std::vector<glm::vec4> read_spheres(const Frontend& f) {
  return read_back<glm::vec4>(f, f.spheres, read_counts(f).vpls);
}
std::vector<gpu::GSample> read_samples(const Frontend& f) {
  return read_back<gpu::GSample>(f, f.samples, size_t(f.layout.shading_width) * f.layout.shading_height);
}
std::vector<glm::vec4> read_shading(const Frontend& f) {
  return read_back<glm::vec4>(f, f.shading, size_t(f.layout.shading_width) * f.layout.shading_height);
}

uint64_t frontend_memory_bytes(const Frontend& f) {
  uint64_t bytes = 0;
  for (const Buffer* b : buffers(f)) bytes += b->size;
  for (const Image* i : images(f))
    bytes += uint64_t(i->width) * i->height * (i == &f.gbuf_depth || i == &f.rsm_depth ? 4 : 16);
  return bytes;
}

}  // namespace slc
