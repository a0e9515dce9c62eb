#include "run.h"
#include "capture.h"
#include "error.h"
#include "images.h"
#include "record.h"
#include "reference_cache.h"

#include <cmath>
#include <fmt/core.h>

namespace slc {

using nlohmann::json;

// Error of the mean of K independent seeds against the exact reference REF, K = 1, 2, 4, ...; and
// each seed's own mean relative bias against SAME (the reference with the run's interleaving:
// what the seeds' mean converges to when the estimate is unbiased), in seed order, into PER_SEED
// (the mean of K seeds has the mean of their biases: the bias is linear in the image).
static json seed_bias(Device& device, const RunConfig& c, const std::string& backend, const Rendered& ref,
                      const Rendered& same, json& per_seed, Progress& progress) {
  const RunOptions& o = c.used;
  FrameConfig one = c.frame;  // one frame of each seed at the run's instant: images only
  one.timeline = {.frames = 1, .warmup = 0, .time = o.time};
  json out = json::array();
  per_seed = json::array();
  std::vector<double> sum(ref.indirect.size(), 0.0);
  std::vector<float> mean(ref.indirect.size());
  for (int k = 1; k <= o.seeds; ++k) {
    one.settings.seed = o.seed + uint32_t(k - 1);
    Rendered r = render(device, *c.scene, one, backend, {.stats = false, .progress = &progress});
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += r.indirect[i];
    per_seed.push_back(error_json(image_error(r.indirect, same.indirect))["mean_rel_bias"]);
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

uint64_t frames_rendered(const RunConfig& c) {
  const RunOptions& o = c.used;
  return uint64_t(o.warmup + o.frames) * uint64_t(o.repeats) + 1 + (o.seeds > 1 ? uint64_t(o.seeds) : 0);
}

// The run's scene at its instant (--time), as its references are posed.
static Scene instant_of(const RunConfig& c) { return c.scene->animation ? scene_at(*c.scene, c.used.time) : *c.scene; }

void check_on_device(Device& device, const RunConfig& c, bool backends) {
  check_device_limits(device.info, c.frame.settings, c.frame.effects);
  if (c.used.errors) check_device_limits(device.info, c.references[0].settings, c.frame.effects);
  if (!backends) return;
  for (const std::string& name : c.backends) create_backend(device, name, c.frame.layout, c.frame.backend);
}

std::vector<std::string> reference_keys(const Device& device, const RunConfig& c) {
  if (!c.used.errors) return {};
  Scene instant = instant_of(c);
  std::vector<std::string> keys;
  for (const ReferenceId& id : c.references) keys.push_back(reference_key(device, instant, id));
  return keys;
}

std::vector<json> run_all(Device& device, const std::vector<const RunConfig*>& configs, ReferenceCache& references,
                          std::vector<PendingImage>* pending) {
  const RunConfig& c = *configs.at(0);
  const Scene& scene = *c.scene;
  const RunOptions& o = c.used;
  const FrameSettings& settings = c.frame.settings;
  const Effects& effects = c.frame.effects;
  // Every (config, backend) in order: each renders on the first config's frames with its own options.
  struct Member {
    const RunConfig* config;
    size_t backend;
  };
  std::vector<Member> members;
  for (const RunConfig* k : configs)
    for (size_t b = 0; b < k->backends.size(); ++b) members.push_back({k, b});
  Scene instant = instant_of(c);
  for (const RunConfig* k : configs) check_on_device(device, *k);  // before the references: a limit fails at once
  // The cost model's estimate (sweep's shards): pixel-VPL pairs of the frames and of the references.
  uint64_t total = frames_rendered(c) + (o.per_frame_stats ? uint64_t(o.frames) : 0);
  double slots = double(vpl_slots(settings, effects)), pixels = double(settings.width) * settings.height;
  double pairs = pixels * slots / double(settings.interleave * settings.interleave) * double(total);
  double n2 = double(settings.interleave * settings.interleave);
  double reference_pairs = o.errors ? pixels * slots * (settings.interleave > 1 ? 1 + 1 / n2 : 1) : 0;
  fmt::print(stderr, "  {}: {} backend(s) x {} frames: {:.3g} pixel-VPL pairs each, {:.3g} for the references{}\n",
             scene.name, members.size(), total, pairs, reference_pairs, o.errors ? " (unless cached)" : "");

  std::vector<PendingImage> images;
  std::vector<json> runs;
  std::vector<std::vector<FrameMedians>> repeats(members.size());
  for (size_t m = 0; m < members.size(); ++m) {
    const RunConfig& k = *members[m].config;
    size_t b = members[m].backend;
    const std::string& name = k.backends[b];
    Progress progress{scene.name + " " + name, total, o.allow_long};
    const Rendered* ref = o.errors ? &reference_for(device, references, instant, c.references[0]) : nullptr;
    RenderHooks hooks{.progress = &progress};
    // Temporal stability of a static scene over frames with their own seeds.
    TemporalStats temporal(ref ? &ref->indirect : nullptr);
    if (!scene.animation && o.frames >= 2)
      hooks.on_frame = [&](int, const Frontend& f) {
        temporal.add(static_cast<const float*>(f.indirect.data), size_t(settings.width) * settings.height * 4);
      };
    if (m == 0) capture_arm();  // --capture: the first frame of the first backend, after the references
    double started = unix_seconds();
    Rendered r = render(device, scene, k.frame, name, hooks);
    json run = run_record(k, b, r);
    repeats[m].push_back(frame_medians(r, started));
    if (!temporal.flicker.empty()) {
      auto numbers = [](const std::vector<double>& v) {  // JSON has no NaN: null
        json out = json::array();
        for (double x : v) out.push_back(std::isfinite(x) ? json(x) : json(nullptr));
        return out;
      };
      run["temporal"] = {{"flicker", numbers(temporal.flicker)}};
      if (ref) run["temporal"]["running_mean_rmse"] = numbers(temporal.running_mean_rmse);
    }
    const std::string& folder = k.used.images;
    std::string stem = folder.empty() ? "" : folder + "/" + scene.name + "_" + name;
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
    if (effects.diffuse && effects.glossy)
      add("counts_diffuse", r.counts.diffuse), add("counts_glossy", r.counts.glossy);

    if (ref) {
      json err = {{"indirect", error_json(image_error(r.indirect, ref->indirect))},
                  {"final", error_json(image_error(r.final_image, ref->final_image))}};
      const Rendered* same = ref;
      if (c.references.size() > 1) {
        same = &reference_for(device, references, instant, c.references[1]);
        err["indirect_vs_interleaved_reference"] = error_json(image_error(r.indirect, same->indirect));
      }
      if (o.seeds > 1) err["seeds"] = seed_bias(device, k, name, *ref, *same, err["seed_bias"], progress);
      run["error"] = err;
      add("error", error_image(r.indirect, ref->indirect));
      if (!stem.empty()) {
        std::string ref_path = folder + "/" + scene.name + "_reference_exact_indirect.exr";
        paths["reference_indirect"] = ref_path;
        images.push_back({ref_path, ref->indirect, settings.width, settings.height});
      }
    }
    run["images"] = paths;
    runs.push_back(run);
  }
  // Rounds 2..R time every backend again, one after the other, so that a drift of the machine's
  // speed reaches each backend alike; each round warms up again (a new front end and backend).
  for (int round = 1; round < o.repeats; ++round)
    for (size_t m = 0; m < members.size(); ++m) {
      FrameConfig again = members[m].config->frame;
      again.timeline.per_frame_stats = false;
      double started = unix_seconds();
      Rendered r = render(device, scene, again, members[m].config->backends[members[m].backend], {.stats = false});
      repeats[m].push_back(frame_medians(r, started));
    }
  for (size_t m = 0; m < members.size(); ++m) add_repeats(runs[m], repeats[m]);
  if (pending)
    pending->insert(pending->end(), std::make_move_iterator(images.begin()), std::make_move_iterator(images.end()));
  else
    write_images(images);
  return runs;
}

}  // namespace slc
