// The front end every backend shares: G-buffer, RSM, VPLs and their bounds, interleaving,
// then (after the backend) de-interleave + filter, direct light and the composite.
#pragma once
#include "backend.h"
#include "config.h"
#include "scene.h"
#include "settings.h"
#include "vk.h"

namespace slc {

struct Frontend {
  Device* device = nullptr;
  FrameSettings settings;
  Effects effects;
  FrameLayout layout;
  gpu::FrameData data{};
  glm::vec3 camera_forward{0, 0, -1};
  uint32_t vertex_count = 0;
  Image gbuf_pos, gbuf_normal, gbuf_depth, rsm_pos, rsm_normal, rsm_depth;
  Buffer frame, vertices, materials, candidates, vpls, counts, compact_groups, bounds, spheres, samples, shading, stats;
  Buffer floor_counts;                   // stats frames: uvec2 per shading pixel (record_floor)
  Buffer direct, indirect, final_image;  // screen layout, host visible
  Buffer vertex_staging;                 // animated meshes only: the next frame's vertices
  bool vertices_pending = false;         // record_front copies vertex_staging into vertices
  Pipeline raster, generate, compact_count, compact_scan, compact_scatter, vpl_bounds, vpl_floor, interleave, resolve,
      direct_light;
  uint32_t resolve_side = 8;  // the resolve filter's groups: side x side pixels
  // Names of the pipelines created, with their variant: passes of a disabled effect get none.
  std::vector<std::string> pipelines;
};

// Throws slc::Error naming the option and value of a setting no device could render.
void check_settings(const FrameSettings& settings);
// Throws slc::Error naming the option and value that exceeds a limit of the device (shared memory
// of the resolve filter, image side, storage buffer range): create_frontend's checks, for a caller
// to make before its first GPU pass.
void check_device_limits(const DeviceInfo& limits, const FrameSettings& settings, const Effects& effects);
// What it creates is freed with it (its members own them).
Frontend create_frontend(Device& device, const Scene& scene, const FrameSettings& settings, const Effects& effects);
// Frees what FRONTEND holds now, before it goes out of scope.
// Sizes of the shading layout and the VPL slots of a configuration.
FrameLayout frame_layout(const FrameSettings& settings, const Effects& effects);
// The frame constants every pass reads: camera, light, culling parameters, sizes and seed.
gpu::FrameData frame_data(const Scene& scene, const FrameSettings& settings, const FrameLayout& layout, uint32_t seed);
// Camera, light and seed of the frame (scene animation changes them between frames).
void set_frame(Frontend& frontend, const Scene& scene, uint32_t seed);
// Posed vertices of an animated scene (same count as at creation), uploaded by the next
// record_front in its "upload" pass. Static scenes never call it: no upload per frame.
void set_vertices(Frontend& frontend, const std::vector<Vertex>& vertices);

// G-buffer, RSM, VPL generation and compaction, bounds, G-buffer interleaving.
void record_front(VkCommandBuffer cmd, Frontend& frontend, GpuTimer& timer);
// Stats frames: the floor of culling with the frame's volumes, per shading pixel and lobe the VPLs of
// its subset whose volume holds its point (shaders/frontend/vpl_floor.comp), into floor_counts.
void record_floor(VkCommandBuffer cmd, Frontend& frontend, GpuTimer& timer);
// De-interleave and filter the backend's output, direct light, composite.
void record_resolve(VkCommandBuffer cmd, Frontend& frontend, GpuTimer& timer);
FrameInputs frame_inputs(const Frontend& frontend);

struct VplCounts {
  uint32_t vpls = 0, diffuse = 0, glossy = 0, texels_dropped = 0;
};
VplCounts read_counts(const Frontend& frontend);
// First VPL index of each interleave subset, then the VPL total (N^2 + 1 entries): subset s is
// VPLs [firsts[s], firsts[s + 1]) (subset-major storage, shaders/common.glsl texel_slot).
std::vector<uint32_t> read_subset_firsts(const Frontend& frontend);
// VPL candidate slots of a configuration: lobes x the RSM's rows padded to whole runs of N^2
// texels (shaders/common.glsl texel_slot).
uint64_t vpl_slots(const FrameSettings& settings, const Effects& effects);
// The row shift of the interleave pattern over SUBSETS = N^2 subsets: the integer nearest
// N^2 / phi that is coprime with N^2 (39 for N = 8).
uint32_t subset_generator(uint32_t subsets);
// Copies of device-local buffers, for tests and oracles (waits for the device).
std::vector<gpu::Vpl> read_vpls(const Frontend& frontend);
std::vector<gpu::VplBounds> read_bounds(const Frontend& frontend);
std::vector<glm::vec4> read_spheres(const Frontend& frontend);
std::vector<gpu::GSample> read_samples(const Frontend& frontend);
std::vector<glm::vec4> read_shading(const Frontend& frontend);
uint64_t frontend_memory_bytes(const Frontend& frontend);

}  // namespace slc
