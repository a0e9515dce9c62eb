#include "render.h"
#include "capture.h"
#include "error.h"
#include "slc_math.h"

#include <algorithm>
#include <chrono>
#include <fmt/core.h>

namespace slc {

static std::vector<float> read_rgba(const Buffer& b, size_t pixels) {
  const float* p = static_cast<const float*>(b.data);
  return std::vector<float>(p, p + pixels * 4);
}

void render_frame(Device& device, Frontend& f, Backend& backend, GpuTimer& timer, bool stats) {
  bool captured = capture_begin(device.instance);  // --capture: this frame, if armed
  VkCommandBuffer cmd = begin_commands(device);
  timer_reset(cmd, timer);
  timer.owner = PassOwner::Frontend;
  record_front(cmd, f, timer);
  if (stats) fill_buffer(cmd, f.stats, 0), record_floor(cmd, f, timer), pass_barrier(cmd);
  timer.owner = PassOwner::Backend;  // every pass the backend times is its own, but for a copy
  backend.record(cmd, frame_inputs(f), timer, stats);
  timer.owner = PassOwner::Frontend;
  record_resolve(cmd, f, timer);
  submit_and_wait(device);
  if (captured) capture_end(device.instance);
}

VplStats read_vpl_stats(const Frontend& f, CountImages* images) {
  return count_vpls(static_cast<const uint32_t*>(f.stats.data), static_cast<const uint32_t*>(f.floor_counts.data),
                    static_cast<const float*>(f.indirect.data), f.settings.width, f.settings.height, f.layout, images);
}

void Progress::frame_done(double seconds) {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (++done == 1) {
    first = seconds;
    double estimate = first * double(total);
    if (estimate >= 10)  // long enough to wait for
      fmt::print(stderr, "  {}: {} frames, about {:.0f} s at the first frame's {:.3g} s\n", what, total, estimate,
                 first);
    if (estimate > 86400 && !allow_long)
      throw Error(
          fmt::format("{}: {} frames would take about {:.1f} days at the first frame's {:.3g} s; "
                      "--allow-long to run them anyway",
                      what, total, estimate / 86400, first));
  }
  if (done < total) line.update(done, total, "frames", elapsed);
}

uint32_t frame_seed(uint32_t seed, int k) {
  return k == 0 ? seed : pcg_hash(pcg_hash(seed) ^ pcg_hash(uint32_t(k) + 0x9e3779b9u));
}

FrameConfig frame_config(const FrameSettings& settings, const Effects& effects, const BackendOptions& given,
                         const Timeline& timeline) {
  FrameLayout layout = frame_layout(settings, effects);
  return {settings, effects, layout, backend_options(given, layout), timeline};
}

Rendered render(Device& device, const Scene& scene, const FrameConfig& config, const std::string& name,
                const RenderHooks& hooks) {
  const FrameSettings& settings = config.settings;
  const Timeline& timeline = config.timeline;
  bool animated = scene.animation.has_value(), moving = animates_meshes(scene);
  auto instant = [&](int k) { return timeline.time + double(k) * timeline.step; };
  Frontend f = create_frontend(device, animated ? scene_at(scene, instant(0)) : scene, settings, config.effects);
  Rendered r;
  std::unique_ptr<Backend> backend = create_backend(device, name, f.layout, config.backend);
  GpuTimer timer = create_timer(device, kFrameTimedPasses);
  size_t pixels = size_t(settings.width) * settings.height;
  auto frame = [&](bool stats) {
    auto begin = std::chrono::steady_clock::now();
    render_frame(device, f, *backend, timer, stats);
    std::chrono::duration<double> seconds = std::chrono::steady_clock::now() - begin;
    if (hooks.progress) hooks.progress->frame_done(seconds.count());
  };
  // Everything of frame K that changes: camera, light, seed, and posed vertices if meshes move.
  auto prepare = [&](int k) {
    uint32_t seed = frame_seed(settings.seed, k);
    if (!animated) return set_frame(f, scene, seed);
    Scene posed = scene_at(scene, instant(k));
    set_frame(f, posed, seed);
    if (moving) set_vertices(f, posed.vertices);
  };
  for (int i = 0; i < timeline.warmup + timeline.frames; ++i) {
    int k = std::max(i - timeline.warmup, 0);
    prepare(k);
    frame(false);
    if (i < timeline.warmup) continue;
    std::map<std::string, double> times;
    r.passes.clear();
    for (const TimedPass& p : timer_read(device, timer)) {
      if (!times.count(p.name)) r.passes.push_back(p.name);
      times[p.name] += p.ms;
      r.owners[p.name] = p.owner;
    }
    r.frame_times.push_back(times);
    FrameRecord rec{instant(k), frame_seed(settings.seed, k), read_counts(f)};
    if (k == 0) {
      r.direct = read_rgba(f.direct, pixels);
      r.indirect = read_rgba(f.indirect, pixels);
      r.final_image = read_rgba(f.final_image, pixels);
      r.vpls = rec.vpls;
    }
    if (hooks.on_frame) hooks.on_frame(k, f);
    if (timeline.per_frame_stats) {
      frame(true);
      rec.stats = read_vpl_stats(f);
    }
    r.frames.push_back(rec);
  }
  r.pipelines = f.pipelines;
  r.report = backend->report();
  if (hooks.stats) {  // the stats frame renders frame 0 again: its counts match its image
    prepare(0);
    frame(true);
    r.stats = read_vpl_stats(f, &r.counts);
    r.report = backend->report();
  }
  r.backend_memory = backend->memory_bytes();
  r.frontend_memory = frontend_memory_bytes(f);
  return r;
}

}  // namespace slc
