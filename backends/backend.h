// The one interface every culling backend implements. A backend reads the front end's
// buffers (shading layout) and writes the indirect light of each shading pixel.
#pragma once
#include "parameter.h"
#include "vk.h"
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace slc {

struct FrameInputs {
  const Buffer& frame;      // gpu::FrameData
  const Buffer& samples;    // gpu::GSample per shading pixel
  const Buffer& materials;  // gpu::Material
  const Buffer& vpls;       // gpu::Vpl, packed subset-major; flux.w holds xi
  const Buffer& bounds;     // gpu::VplBounds per VPL
  const Buffer& spheres;    // vec4 per VPL: view-space bounding sphere, centre xyz, w radius (< 0: a spheroid's)
  const Buffer& counts;     // uint: [0] VPLs; from SLC_COUNT_SUBSETS each subset's first VPL (config.h)
  const Buffer& shading;    // out: vec4 indirect per shading pixel
  const Buffer& stats;      // out in stats frames: uvec4 per shading pixel, VPLs tested and accepted per lobe
                            // (diffuse tested, diffuse accepted, glossy tested, glossy accepted)
};

struct FrameLayout {  // sizes fixed for the life of a backend
  uint32_t shading_width = 0, shading_height = 0, sub_width = 0, sub_height = 0, interleave = 1;
  uint32_t vpl_slots = 0;
  bool glossy = false;  // the frame has glossy VPLs (ellipsoid volumes)
};

// Every backend's own parameters (the rows each registers, parameters.h) by key: a JSON object.
// A backend is made with all of them resolved (backend_options), so it reads each with at().
using BackendOptions = nlohmann::json;

class Backend {
 public:
  virtual ~Backend() = default;
  // Records this backend's passes, each timed under its own name. STATS fills inputs.stats.
  virtual void record(VkCommandBuffer cmd, const FrameInputs& inputs, GpuTimer& timer, bool stats) = 0;
  virtual uint64_t memory_bytes() const = 0;                            // device memory this backend allocated
  virtual nlohmann::json report() { return nlohmann::json::object(); }  // backend-specific results, read after a frame
};

// The tile side (sub-image pixels) of both tiled and clustered when --tile / --cluster-tile is 0, for
// interleave N, chosen by measurement
// (lavapipe, CPU seconds of whole runs): at N = 8 tiles of 8 beat 16 by 15-20% at 640x360 (RSM
// 128, both scenes), and at 1920x1080 (RSM 256, glossy-ring) tiles of 4 / 8 / 16 took 11.7 / 8.5 /
// 9.5 s; at N = 1 tiles of 16 are as fast as 8 and faster than 32.
uint32_t default_tile(uint32_t interleave);
// A tile side of 0 as default_tile(layout.interleave): the Parameter::resolve of cluster_tile (tiled's
// tile halves it where its culling runs in two levels: resolve_tiled_tile, tiled.cpp).
nlohmann::json resolve_tile(const nlohmann::json& side, const FrameLayout& layout);

// Throws slc::Error on an unknown NAME (one of backend_names()).
void check_backend(const std::string& name);
// Every backend's parameter: the value GIVEN (checked) or its default, resolved for LAYOUT (a tile
// side of 0 becomes default_tile). Throws slc::Error naming the parameter and value.
BackendOptions backend_options(const BackendOptions& given, const FrameLayout& layout);
// The rows every backend registered, in registry order.
const std::vector<Parameter>& backend_parameters();
// NAME: see backend_names(). OPTIONS: resolved (backend_options), once per configuration: a backend
// reads each of its own with at().
std::unique_ptr<Backend> create_backend(Device& device, const std::string& name, const FrameLayout& layout,
                                        const BackendOptions& options);
std::vector<std::string> backend_names();
// Every backend in registry order, for `slcbench backends --json` (the scripts' one list of backends):
// [{name, kind, parameters, defaults}], kind "exact" (the exact reference: every VPL, no stochastic
// range), "unculled" (every VPL through the acceptance test: the estimate with nothing culled) or
// "culling" (the same estimate, VPLs culled first), parameters the keys of its own rows of the
// parameter table, defaults those recorded as given (not resolved) with their defaults.
nlohmann::json backends_json();

}  // namespace slc
