// One configuration rendered by one backend: the timed frames along a timeline, the stats
// frame, read-backs of the images and counts.
#pragma once
#include "backend.h"
#include "frontend.h"
#include "metrics.h"
#include "progress.h"
#include "scene.h"
#include "vk.h"

#include <chrono>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace slc {

// Long work made visible: the estimate of the whole from the first frame, progress lines
// (core/progress.h), and a stop (slc::Error) when the estimate is over a day unless ALLOW_LONG
// (--allow-long).
struct Progress {
  std::string what;    // "cornell-box unculled"
  uint64_t total = 0;  // frames the work renders
  bool allow_long = false;
  uint64_t done = 0;
  double first = 0;  // seconds the first frame took
  ProgressLine line{what};
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  void frame_done(double seconds);  // SECONDS: the frame's own
};

// The frames a render covers: WARMUP untimed frames of frame 0, then timed frame k at time + k *
// step with seed frame_seed(seed, k). Frame 0 is the run's record frame: its images, VPL counts
// and stats frame are what Rendered (and the results record) hold. The values are the parameter
// table's (--frames, --warmup, --time, --time-step, --per-frame-stats), checked there.
struct Timeline {
  int frames = 1, warmup = 0;
  double time = 0, step = 0;
  bool per_frame_stats = false;  // a stats frame after every timed frame
};

// One configuration as render() takes it, resolved once (frame_config): a run resolves its own
// (bench/options.h, RunConfig::frame), a test makes one from the settings it renders.
struct FrameConfig {
  FrameSettings settings;
  Effects effects;
  FrameLayout layout;      // frame_layout(settings, effects)
  BackendOptions backend;  // every backend's own parameters, resolved for LAYOUT (backend_options)
  Timeline timeline;
};
// The layout and the backends' options (GIVEN: checked, defaults filled in, resolved) of a frame.
FrameConfig frame_config(const FrameSettings& settings, const Effects& effects, const BackendOptions& given = {},
                         const Timeline& timeline = {});

// What one render() call adds to its configuration.
struct RenderHooks {
  bool stats = true;  // one stats frame of frame 0 after the timed ones
  // Called after each timed frame k with its images in the front end's host-visible buffers.
  std::function<void(int k, const Frontend& frontend)> on_frame;
  Progress* progress = nullptr;  // told of every frame rendered
};

// Seed of xi in timed frame K: SEED itself for frame 0, a PCG-hash mix of (SEED, K) after it.
uint32_t frame_seed(uint32_t seed, int k);

struct FrameRecord {  // one timed frame
  double time = 0;
  uint32_t seed = 0;
  VplCounts vpls;
  std::optional<VplStats> stats;  // Timeline::per_frame_stats only
};

// Rendered output of one backend on one configuration (screen layout, RGBA, A = coverage).
struct Rendered {
  std::vector<float> direct, indirect, final_image;
  CountImages counts;                                      // of the stats frame
  std::vector<std::map<std::string, double>> frame_times;  // per timed frame: pass -> ms
  std::vector<FrameRecord> frames;                         // per timed frame, same order
  std::vector<std::string> passes;                         // timed passes, in order
  std::map<std::string, PassOwner> owners;                 // of each pass: the backend's time is that of its own
  std::vector<std::string> pipelines;                      // created by the front end (Frontend::pipelines)
  VplCounts vpls;
  VplStats stats;
  uint64_t backend_memory = 0, frontend_memory = 0;
  nlohmann::json report;
};

// The counts of the stats frame FRONTEND just rendered (count_vpls); IMAGES: the count images too.
VplStats read_vpl_stats(const Frontend& frontend, CountImages* images = nullptr);

// Records and runs one whole frame: front end, BACKEND, resolve. STATS: fill frontend.stats.
void render_frame(Device& device, Frontend& frontend, Backend& backend, GpuTimer& timer, bool stats);

// Renders CONFIG's timeline of SCENE with backend NAME and, with HOOKS.stats, one stats frame of
// frame 0. An animated scene is posed anew every frame (scene_at).
Rendered render(Device& device, const Scene& scene, const FrameConfig& config, const std::string& name,
                const RenderHooks& hooks = {});

}  // namespace slc
