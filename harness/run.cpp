#include "run.h"
#include "error.h"
#include "reference_cache.h"
#include "images.h"
#include "metrics.h"
#include "slc_math.h"
#include "tiled/tiled.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <ctime>
#include <fmt/core.h>

namespace slc {

using nlohmann::json;

static std::vector<float> read_rgba(const Buffer& b, size_t pixels) {
  const float* p = static_cast<const float*>(b.data);
  return std::vector<float>(p, p + pixels * 4);
}

// Copies a backend makes of its result into the shading buffer: timed, outside the backend's time.
static const std::vector<std::string> kCopyPasses{"splat_copy"};
static const std::vector<std::string> kFrontPasses{"upload",     "gbuffer", "rsm",    "vpl_generate",
                                                   "vpl_bounds", "interleave", "direct", "resolve"};

bool is_backend_pass(const std::string& pass) {
  auto in = [&](const std::vector<std::string>& v) { return std::find(v.begin(), v.end(), pass) != v.end(); };
  return !in(kFrontPasses) && !in(kCopyPasses);
}

void render_frame(Device& device, Frontend& f, Backend& backend, GpuTimer& timer, bool stats) {
  VkCommandBuffer cmd = begin_commands(device);
  timer_reset(cmd, timer);
  record_front(cmd, f, timer);
  if (stats) fill_buffer(cmd, f.stats, 0), pass_barrier(cmd);
  backend.record(cmd, frame_inputs(f), timer, stats);
  record_resolve(cmd, f, timer);
  submit_and_wait(device);
}

uint32_t frame_seed(uint32_t seed, int k) {
  return k == 0 ? seed : pcg_hash(pcg_hash(seed) ^ pcg_hash(uint32_t(k) + 0x9e3779b9u));
}

void check_frames(int frames, int warmup, double time, double step) {
  if (frames < 1) throw Error(fmt::format("--frames: {}: must be >= 1", frames));
  if (warmup < 0) throw Error(fmt::format("--warmup: {}: must be >= 0", warmup));
  if (!std::isfinite(time)) throw Error(fmt::format("--time: {}: must be finite", time));
  if (!(step >= 0) || !std::isfinite(step)) throw Error(fmt::format("--time-step: {}: must be >= 0 and finite", step));
}

Rendered render(Device& device, const Scene& scene, const FrameSettings& settings, const Effects& effects,
                const std::string& backend_name, const BackendOptions& options, int frames, int warmup,
                const Timeline& timeline, bool stats) {
  check_frames(frames, warmup, timeline.time, timeline.step);
  bool animated = scene.animation.has_value(), moving = animates_meshes(scene);
  auto instant = [&](int k) { return timeline.time + double(k) * timeline.step; };
  Frontend f = create_frontend(device, animated ? scene_at(scene, instant(0)) : scene, settings, effects);
  Rendered r;
  GpuTimer timer;
  try {
    std::unique_ptr<Backend> backend = create_backend(device, backend_name, f.layout, options);
    timer = create_timer(device, kFrameTimedPasses);
    size_t pixels = size_t(settings.width) * settings.height;
    auto frame = [&](bool stats) { render_frame(device, f, *backend, timer, stats); };
    // Everything of frame K that changes: camera, light, seed, and posed vertices if meshes move.
    auto prepare = [&](int k) {
      uint32_t seed = frame_seed(settings.seed, k);
      if (!animated) return set_frame(f, scene, seed);
      Scene posed = scene_at(scene, instant(k));
      set_frame(f, posed, seed);
      if (moving) set_vertices(f, posed.vertices);
    };
    // Per-pixel counts of the stats frame just rendered; IMAGES: the count images too.
    auto count = [&](CountImages* images) {
      return count_vpls(static_cast<const uint32_t*>(f.stats.data), static_cast<const float*>(f.indirect.data),
                        settings.width, settings.height, f.layout, images);
    };
    for (int i = 0; i < warmup + frames; ++i) {
      int k = std::max(i - warmup, 0);
      prepare(k);
      frame(false);
      if (i < warmup) continue;
      std::map<std::string, double> times;
      r.passes.clear();
      for (auto& [name, ms] : timer_read(device, timer)) {
        if (!times.count(name)) r.passes.push_back(name);
        times[name] += ms;
      }
      r.frame_times.push_back(times);
      FrameRecord rec{instant(k), frame_seed(settings.seed, k), read_counts(f)};
      if (k == 0) {
        r.direct = read_rgba(f.direct, pixels);
        r.indirect = read_rgba(f.indirect, pixels);
        r.final_image = read_rgba(f.final_image, pixels);
        r.vpls = rec.vpls;
      }
      if (timeline.on_frame) timeline.on_frame(k, f);
      if (timeline.per_frame_stats) {
        frame(true);
        rec.stats = count(nullptr);
      }
      r.frames.push_back(rec);
    }
    r.pipelines = f.pipelines;
    r.report = backend->report();
    if (stats) {  // the stats frame renders frame 0 again: its counts match its image
      prepare(0);
      frame(true);
      r.stats = count(&r.counts);
      r.report = backend->report();
    }
    r.backend_memory = backend->memory_bytes();
    r.frontend_memory = frontend_memory_bytes(f);
    destroy_timer(device, timer);
  } catch (...) {
    destroy_timer(device, timer);
    destroy_frontend(f);
    throw;
  }
  destroy_frontend(f);
  return r;
}

json device_json(const Device& d) {
  const DeviceInfo& i = d.info;
  return {{"name", i.name},
          {"type", i.type},
          {"driver", i.driver},
          {"api_version", fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(i.api_version), VK_API_VERSION_MINOR(i.api_version),
                                      VK_API_VERSION_PATCH(i.api_version))},
          {"index", i.index},
          {"timestamps", i.timestamps},
          {"geometry_shader", i.geometry_shader},
          {"conservative_rasterization", i.conservative_raster},
          {"shared_memory_bytes", i.shared_memory},
          {"subgroup_size", i.subgroup_size},
          {"max_storage_buffer_range", i.max_storage_buffer_range},
          {"device_local_bytes", i.device_local_bytes}};
}

extern const char* const kBuildCommit;  // build_commit.cpp, generated at build time


json results_header(const Device& device) {
  char stamp[32];
  std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
#ifdef NDEBUG
  const char* build = "Release";
#else
  const char* build = "Debug";
#endif
  return {{"schema_version", 1},
          {"tool", {{"name", "slcbench"}, {"git_commit", kBuildCommit}, {"build_type", build}}},
          {"created", stamp},
          {"device", device_json(device)},
          {"runs", json::array()}};
}

static json error_json(const ImageError& e) {
  return {{"rmse", e.rmse}, {"rel_mse", e.rel_mse}, {"mean_rel_bias", e.mean_rel_bias}, {"max_abs", e.max_abs}};
}

// VPLs per pixel of both lobes together, and of each lobe (0 where the run has none).
static json stats_json(const VplStats& s) {
  auto lobe = [](const LobeStats& l) {
    return json{{"vpls_per_pixel", l.vpls_per_pixel}, {"fp_vpls_per_pixel", l.fp_vpls_per_pixel}};
  };
  json out = lobe(s.all);
  out["covered_pixels"] = s.covered_pixels;
  out["diffuse"] = lobe(s.diffuse);
  out["glossy"] = lobe(s.glossy);
  return out;
}

static json time_stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  double median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return {{"median", median}, {"min", v.front()}, {"max", v.back()}};
}

// Error of the mean of K independent seeds against the exact reference, K = 1, 2, 4, ...
static json seed_bias(Device& device, const Scene& scene, FrameSettings s, const Effects& effects, const std::string& backend,
                      const RunOptions& o, const Rendered& ref) {
  json out = json::array();
  std::vector<double> sum(ref.indirect.size(), 0.0);
  std::vector<float> mean(ref.indirect.size());
  for (int k = 1; k <= o.seeds; ++k) {
    s.seed = o.seed + uint32_t(k - 1);
    Rendered r = render(device, scene, s, effects, backend, o.backend, 1, 0, Timeline{o.time}, false);  // images only
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += r.indirect[i];
    if ((k & (k - 1)) != 0) continue;
    for (size_t i = 0; i < sum.size(); ++i) mean[i] = float(sum[i] / k);
    json e = error_json(image_error(mean, ref.indirect));
    e["k"] = k;
    out.push_back(e);
  }
  return out;
}


void write_images(const std::vector<PendingImage>& images) {
  for (auto& i : images) write_exr(i.path, i.width, i.height, i.rgba);
}

std::vector<json> run_all(Device& device, const RunOptions& o, std::vector<PendingImage>* pending) {
  Scene scene = prepare_scene(o);
  FrameSettings settings = frame_settings(scene, o);
  Effects effects = effects_for(scene, o);
  std::vector<std::string> backends = o.backends;
  if (backends.size() == 1 && backends[0] == "all") backends = backend_names();

  double step = o.time_step.value_or(scene.animation ? scene.animation->frame_step : 0.0);
  std::optional<Scene> posed;  // the record frame's instant, --time
  if (scene.animation) posed = scene_at(scene, o.time);
  const Scene& instant = posed ? *posed : scene;
  FrameSettings exact = settings;
  exact.interleave = 1;

  std::vector<PendingImage> images;
  std::vector<json> runs;
  for (const std::string& name : backends) {
    const Rendered* ref = o.errors ? &reference_for(device, instant, exact, effects) : nullptr;
    Timeline timeline{o.time, step, o.per_frame_stats};
    // Temporal stability of a static scene over frames with their own seeds: the flicker of
    // the indirect image, and how fast the running mean converges to the exact reference.
    json flicker = json::array(), running_rmse = json::array();
    std::vector<float> previous, mean;
    std::vector<double> sum;
    auto number = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
    if (!scene.animation && o.frames >= 2)
      timeline.on_frame = [&](int k, const Frontend& f) {
        const float* image = static_cast<const float*>(f.indirect.data);
        size_t n = size_t(settings.width) * settings.height * 4;
        if (k == 0) {
          flicker.push_back(nullptr);
        } else {
          double diff = 0, norm = 0;
          for (size_t i = 0; i < n; ++i) {
            if (i % 4 == 3 || !(image[i - i % 4 + 3] > 0)) continue;
            double d = double(image[i]) - previous[i];
            diff += d * d, norm += double(image[i]) * image[i];
          }
          flicker.push_back(norm > 0 ? number(std::sqrt(diff / norm)) : json(nullptr));
        }
        previous.assign(image, image + n);
        if (!ref) return;
        sum.resize(n, 0.0), mean.resize(n);
        for (size_t i = 0; i < n; ++i) sum[i] += image[i], mean[i] = float(sum[i] / (k + 1));
        running_rmse.push_back(number(image_error(mean, ref->indirect).rmse));
      };
    Rendered r = render(device, scene, settings, effects, name, o.backend, o.frames, o.warmup, timeline);
    json run;
    run["scene"] = scene.name;
    run["scene_path"] = scene.path;
    run["backend"] = name;
    run["status"] = "ok";
    std::vector<std::string> effect_names;
    if (effects.direct) effect_names.push_back("direct");
    if (effects.diffuse) effect_names.push_back("diffuse");
    if (effects.glossy) effect_names.push_back("glossy");
    run["parameters"] = {{"width", settings.width}, {"height", settings.height}, {"rsm", settings.rsm},
                         {"interleave", settings.interleave}, {"error_bound", settings.delta},
                         {"dmin", settings.dmin}, {"seed", settings.seed}, {"range", o.range},
                         {"bounds", o.bounds}, {"frames", o.frames}, {"warmup", o.warmup}, {"seeds", o.seeds},
                         {"alpha", o.alpha ? json(*o.alpha) : json(nullptr)}, {"effects", effect_names},
                         {"tile", o.backend.tile ? o.backend.tile : default_tile(uint32_t(settings.interleave))},
                         {"cluster_tile", o.backend.cluster_tile}, {"cluster_slices", o.backend.cluster_slices},
                         {"conservative", o.backend.conservative}, {"tile_units", "sub-image pixels"},
                         {"time", o.time}, {"time_step", step},
                         {"per_frame_stats", o.per_frame_stats}};
    if (scene.animation) {
      json targets = json::array();
      for (const Track& t : scene.animation->tracks) targets.push_back(t.name);
      run["animation"] = {{"duration", scene.animation->duration}, {"frame_step", scene.animation->frame_step},
                          {"targets", targets}};
    }
    run["passes"] = r.passes;
    run["pipelines"] = r.pipelines;
    json times = json::object();
    std::vector<double> frame_total, backend_total;
    for (auto& pass : r.passes) {
      std::vector<double> v;
      for (auto& t : r.frame_times) v.push_back(t.at(pass));
      times[pass] = time_stats(v);
    }
    for (auto& t : r.frame_times) {
      double all = 0, own = 0;
      for (auto& [pass, ms] : t) {
        all += ms;
        if (is_backend_pass(pass)) own += ms;
      }
      frame_total.push_back(all), backend_total.push_back(own);
    }
    times["frame"] = time_stats(frame_total);
    times["backend"] = time_stats(backend_total);
    run["times_ms"] = times;
    run["frame_times_ms"] = frame_total;
    json frames = json::array();
    for (size_t k = 0; k < r.frames.size(); ++k) {
      const FrameRecord& fr = r.frames[k];
      json t(r.frame_times[k]);
      t["frame"] = frame_total[k], t["backend"] = backend_total[k];
      json rec = {{"time", fr.time}, {"seed", fr.seed}, {"times_ms", t},
                  {"vpls", {{"generated", fr.vpls.vpls}, {"diffuse", fr.vpls.diffuse}, {"glossy", fr.vpls.glossy},
                            {"texels_dropped", fr.vpls.texels_dropped}}}};
      if (fr.stats) rec["stats"] = stats_json(*fr.stats);
      frames.push_back(rec);
    }
    run["frames"] = frames;
    if (!flicker.empty()) {
      run["temporal"] = {{"flicker", flicker}};
      if (ref) run["temporal"]["running_mean_rmse"] = running_rmse;
    }
    run["vpls"] = {{"generated", r.vpls.vpls}, {"diffuse", r.vpls.diffuse}, {"glossy", r.vpls.glossy},
                   {"texels_dropped", r.vpls.texels_dropped}, {"slots", effects.diffuse || effects.glossy ? vpl_slots(settings, effects) : 0}};
    run["stats"] = stats_json(r.stats);
    run["memory_bytes"] = {{"frontend", r.frontend_memory}, {"backend", r.backend_memory}};
    run["backend_report"] = r.report;

    std::string stem = o.images.empty() ? "" : o.images + "/" + scene.name + "_" + name;
    json paths = json::object();
    auto add = [&](const std::string& kind, const std::vector<float>& image) {
      if (stem.empty() || image.empty()) return;
      paths[kind] = stem + "_" + kind + ".exr";
      images.push_back({paths[kind], image, settings.width, settings.height});
    };
    add("direct", r.direct);
    add("indirect", r.indirect);
    add("final", r.final_image);
    add("counts", r.counts.all);
    if (effects.diffuse && effects.glossy) add("counts_diffuse", r.counts.diffuse), add("counts_glossy", r.counts.glossy);

    if (ref) {
      json err = {{"indirect", error_json(image_error(r.indirect, ref->indirect))},
                  {"final", error_json(image_error(r.final_image, ref->final_image))}};
      if (settings.interleave > 1) {
        const Rendered& iref = reference_for(device, instant, settings, effects);
        err["indirect_vs_interleaved_reference"] = error_json(image_error(r.indirect, iref.indirect));
      }
      if (o.seeds > 1) err["seeds"] = seed_bias(device, scene, settings, effects, name, o, *ref);
      run["error"] = err;
      add("error", error_image(r.indirect, ref->indirect));
      if (!stem.empty()) {
        std::string ref_path = o.images + "/" + scene.name + "_reference_exact_indirect.exr";
        paths["reference_indirect"] = ref_path;
        images.push_back({ref_path, ref->indirect, settings.width, settings.height});
      }
    }
    run["images"] = paths;
    runs.push_back(run);
  }
  if (pending) pending->insert(pending->end(), std::make_move_iterator(images.begin()), std::make_move_iterator(images.end()));
  else write_images(images);
  return runs;
}

} // namespace slc
