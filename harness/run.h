// One configuration rendered by one or more backends on the same frames: timings, counts,
// error against the exact reference, images and the results record.
#pragma once
#include "backend.h"
#include "frontend.h"
#include "scene.h"
#include "vk.h"

#include <functional>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace slc {

struct RunOptions {
  std::string scene = "cornell-box", assets;
  std::vector<std::string> backends{"reference"};
  // Overrides of the scene's render defaults.
  std::optional<int> width, height, rsm, interleave;
  std::optional<float> error_bound, dmin, alpha;
  uint32_t seed = 1;
  std::string range = "stochastic", bounds = "ellipsoid", effects;
  int frames = 5, warmup = 1;
  int seeds = 1;  // > 1: also the error of the K-seed mean image, K = 1, 2, 4, ... <= seeds
  BackendOptions backend;
  std::string images;  // folder for EXR images; empty: none
  bool errors = true;  // compare against the exact (and the interleaved) reference
  double time = 0;                  // --time: instant of the first timed frame, seconds
  std::optional<double> time_step;  // --time-step; default: the scene's frame_step (static scene: 0)
  bool per_frame_stats = false;     // --per-frame-stats: one stats frame after every timed frame
};

// The instants a render covers: timed frame k is at time + k * step with seed
// frame_seed(seed, k); warmup frames render frame 0. Frame 0 is the run's record frame: its
// images, VPL counts and stats frame are what Rendered (and the results record) hold.
struct Timeline {
  double time = 0, step = 0;
  bool per_frame_stats = false;
  // Called after each timed frame k with its images in the front end's host-visible buffers.
  std::function<void(int k, const Frontend& frontend)> on_frame;
};

// Seed of xi in timed frame K: SEED itself for frame 0, a PCG-hash mix of (SEED, K) after it.
uint32_t frame_seed(uint32_t seed, int k);

struct FrameRecord {  // one timed frame
  double time = 0;
  uint32_t seed = 0;
  VplCounts vpls;
  bool has_stats = false;  // Timeline::per_frame_stats and a backend that counts
  double vpls_per_pixel = 0, fp_vpls_per_pixel = 0;
  size_t covered_pixels = 0;
};

// Rendered output of one backend on one configuration (screen layout, RGBA, A = coverage).
struct Rendered {
  std::vector<float> direct, indirect, final_image, counts;  // counts: R tested, G false positives, B accepted
  std::vector<std::map<std::string, double>> frame_times;  // per timed frame: pass -> ms
  std::vector<FrameRecord> frames;                         // per timed frame, same order
  std::vector<std::string> passes;     // timed passes, in order
  std::vector<std::string> pipelines;  // created by the front end (Frontend::pipelines)
  VplCounts vpls;
  double vpls_per_pixel = 0, fp_vpls_per_pixel = 0;
  size_t covered_pixels = 0;
  bool has_stats = false;
  uint64_t backend_memory = 0, frontend_memory = 0;
  nlohmann::json report;
};

Scene prepare_scene(const RunOptions& options);
FrameSettings frame_settings(const Scene& scene, const RunOptions& options);
// --effects if given, else the scene's "effects", else what its materials call for: diffuse
// and glossy VPLs where a triangle's material has that lobe, direct light always.
Effects effects_for(const Scene& scene, const RunOptions& options);

// Records and runs one whole frame: front end, BACKEND, resolve. STATS: fill frontend.stats.
void render_frame(Device& device, Frontend& frontend, Backend& backend, GpuTimer& timer, bool stats);

// Renders WARMUP + FRAMES timed frames along TIMELINE and, when the backend can count, one
// stats frame of frame 0. An animated scene is posed anew every frame (scene_at).
Rendered render(Device& device, const Scene& scene, const FrameSettings& settings, const Effects& effects,
                const std::string& backend, const BackendOptions& options, int frames, int warmup,
                const Timeline& timeline = {});

// Exact reference (no culling) of a configuration, cached by everything it depends on: in
// memory, and on disk under the folder set here (empty: memory only).
void set_reference_cache(const std::string& folder);
const Rendered& reference_for(Device& device, const Scene& scene, FrameSettings settings, const Effects& effects);

nlohmann::json device_json(const Device& device);
nlohmann::json results_header(const Device& device);
// Runs every backend of OPTIONS on the same configuration; one record per backend.
// Images are written when every backend has rendered; with PENDING they are appended there
// instead, for the caller to write once all of its work has succeeded.
struct PendingImage {
  std::string path;
  std::vector<float> rgba;
  int width = 0, height = 0;
};
std::vector<nlohmann::json> run_all(Device& device, const RunOptions& options,
                                    std::vector<PendingImage>* pending = nullptr);
void write_images(const std::vector<PendingImage>& images);

} // namespace slc
