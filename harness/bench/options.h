// What a run is asked for (RunOptions: the command line or a sweep plan, through the parameter
// table of parameters.h), checked before any GPU work (a bad value fails in well under a second,
// with the option and value named) and resolved once against the scene (RunConfig).
#pragma once
#include "backend.h"
#include "render.h"
#include "scene.h"

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace slc {

// A run as given: each parameter's field (its row in parameters.cpp sets and gets it; its default
// is the row's); an empty optional is the scene's default.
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
  bool in_plan = false;             // a sweep plan's run (expand_plan): its records carry config_id
};

// A run's identity in its plan: the results' config_id, what --resume and merge match (scene,
// backend, the axes, and the backend's own options off their defaults).
std::string config_id(const RunOptions& run);

// The scene files a command reads, each once (a sweep of many runs reads a scene at its start, not
// per run): by name (or path) and assets folder, and each with --alpha applied once per value.
struct SceneFiles {
  std::map<std::string, std::shared_ptr<const Scene>> loaded;
  const Scene& get(const std::string& scene, const std::string& assets);  // load_scene the first time
  // The scene of OPTIONS (scene, assets, alpha): --alpha overrides the GGX alpha of every glossy material.
  std::shared_ptr<const Scene> prepared(const RunOptions& options);
};

// What an exact reference depends on, as a run resolves it: the one definition that the shard
// key, the sweep's references still to render and the cache key (reference_cache.h) are made of.
struct ReferenceId {
  std::string scene;           // as the run names it (RunOptions::scene)
  std::optional<float> alpha;  // --alpha, which changes the scene's materials
  double time = 0;             // the instant it is posed at (--time)
  FrameSettings settings;      // the run's, with no xi and no culling: seed 1, delta 1, stochastic, ellipsoid
  Effects effects;
  // Without a device: "cornell-box|640x360|rsm256|dmin0.01|truetruetrue|alphascene|t0" (the
  // sweep's shard key), and "|nN" after it for an interleaved reference (N > 1).
  std::string text() const;
  // Pixels x VPL slots / N^2: what rendering it costs, for estimates.
  double work() const;
};

// One run's configuration, checked and resolved once (resolve): what render, the backends, the
// references, the shard key, the ETA and the record read. Nothing resolves it again.
struct RunConfig {
  RunOptions used;                     // every parameter as used: the recorded values
  std::vector<std::string> ids;        // a plan's run: each backend's config_id (of the options as given)
  std::shared_ptr<const Scene> scene;  // with --alpha applied
  std::vector<std::string> backends;   // "all" spelled out
  FrameConfig frame;                   // settings, effects, layout, the backends' options resolved, timeline
  // The exact reference (no interleaving) and, at N > 1, the interleaved one: what the errors
  // are measured against (used.errors), and the exact one's text the shard key either way.
  std::vector<ReferenceId> references;
};

// GIVEN over SCENE (prepared: SceneFiles::prepared): the scene's defaults filled in (sizes, delta,
// dmin, time step, effects) and the backends' options resolved. Throws slc::Error naming the
// option or scene field and the value.
RunConfig resolve(std::shared_ptr<const Scene> scene, const RunOptions& given);
// GIVEN with its scene from FILES (null: read here).
RunConfig resolve(const RunOptions& given, SceneFiles* files = nullptr);
// The effects of SCENE when none are given: its "effects", else what its materials call for
// (diffuse and glossy VPLs where a triangle's material has that lobe), direct light always.
Effects scene_effects(const Scene& scene);

// Every run of RUNS checked without a device (scene included: it is loaded and checked) and
// resolved; throws slc::Error naming the option, plan field or scene field and the value.
// FILES: where to read the scenes (null: read here, once each).
std::vector<RunConfig> check_options(const std::vector<RunOptions>& runs, SceneFiles* files = nullptr);

}  // namespace slc
