// What a run is asked for (command line or sweep plan, through the parameter table of
// parameters.h), resolved against the scene, and checked before any GPU work: a bad value fails in
// well under a second, with the option and value named.
#pragma once
#include "backend.h"
#include "frontend.h"
#include "scene.h"

#include <map>
#include <optional>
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
  int repeats = 1;                  // R: the warm-up and timed frames R times, every backend in turn each round
  int seeds = 1;                    // > 1: also the error of the K-seed mean image, K = 1, 2, 4, ... <= seeds
  BackendOptions backend;           // the backends' own parameters given, by key
  std::string images;               // folder for EXR images; empty: none
  bool errors = true;               // compare against the exact (and the interleaved) reference
  double time = 0;                  // --time: instant of the first timed frame, seconds
  std::optional<double> time_step;  // --time-step; default: the scene's frame_step (static scene: 0)
  bool per_frame_stats = false;     // --per-frame-stats: one stats frame after every timed frame
  bool allow_long = false;          // --allow-long: run even when the estimate is over a day
};

// The scene files a command reads, each once (a sweep of many runs reads a scene at its start, not
// per run): by name (or path) and assets folder.
struct SceneFiles {
  std::map<std::string, Scene> loaded;
  const Scene& get(const std::string& scene, const std::string& assets);  // load_scene the first time
};

Scene prepare_scene(const RunOptions& options);
Scene prepare_scene(Scene loaded, const RunOptions& options);  // LOADED: load_scene of options.scene
FrameSettings frame_settings(const Scene& scene, const RunOptions& options);
// --effects if given, else the scene's "effects", else what its materials call for: diffuse
// and glossy VPLs where a triangle's material has that lobe, direct light always.
Effects effects_for(const Scene& scene, const RunOptions& options);

// O with every default filled in from SCENE (sizes, delta, dmin, time step, effects) and the
// backends' options resolved: the values a run uses and records.
RunOptions resolved_options(const Scene& scene, RunOptions o);

// Every value of O (scene included: it is loaded and checked) that can be checked without a
// device; throws slc::Error naming the option, plan field or scene field and the value.
// FILES: where to read the scenes (null: read here, once each).
void check_options(const std::vector<RunOptions>& runs, SceneFiles* files = nullptr);

}  // namespace slc
