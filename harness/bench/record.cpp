#include "record.h"
#include "parameters.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fmt/core.h>

namespace slc {

using nlohmann::json;

json device_json(const Device& d) {
  const DeviceInfo& i = d.info;
  return {{"name", i.name},
          {"type", i.type},
          {"driver", i.driver},
          {"api_version", fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(i.api_version),
                                      VK_API_VERSION_MINOR(i.api_version), VK_API_VERSION_PATCH(i.api_version))},
          {"index", i.index},
          {"timestamps", i.timestamps},
          {"geometry_shader", i.geometry_shader},
          {"conservative_rasterization", i.conservative_raster},
          {"shared_memory_bytes", i.shared_memory},
          {"subgroup_size", i.subgroup_size},
          {"subgroup_ballot", i.subgroup_ballot},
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

json error_json(const ImageError& e) {
  return {{"rmse", e.rmse}, {"rel_mse", e.rel_mse}, {"mean_rel_bias", e.mean_rel_bias}, {"max_abs", e.max_abs}};
}

// VPLs per pixel of both lobes together, and of each lobe (0 where the run has none).
static json stats_json(const VplStats& s) {
  auto lobe = [](const LobeStats& l) {
    return json{{"vpls_per_pixel", l.vpls_per_pixel},
                {"fp_vpls_per_pixel", l.fp_vpls_per_pixel},
                {"floor_vpls_per_pixel", l.floor_vpls_per_pixel}};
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

// Per timed frame: every pass summed, and the backend's own passes summed.
static std::pair<std::vector<double>, std::vector<double>> frame_totals(const Rendered& r) {
  std::vector<double> frame_total, backend_total;
  for (auto& t : r.frame_times) {
    double all = 0, own = 0;
    for (auto& [pass, ms] : t) {
      all += ms;
      if (r.owners.at(pass) == PassOwner::Backend) own += ms;
    }
    frame_total.push_back(all), backend_total.push_back(own);
  }
  return {frame_total, backend_total};
}

FrameMedians frame_medians(const Rendered& r, double started) {
  auto [frame_total, backend_total] = frame_totals(r);
  return {time_stats(frame_total)["median"], time_stats(backend_total)["median"], started};
}

double unix_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

void add_repeats(json& run, const std::vector<FrameMedians>& repeats) {
  for (const char* key : {"frame", "backend"}) {
    std::vector<double> medians;
    for (const FrameMedians& m : repeats) medians.push_back(key == std::string("frame") ? m.frame : m.backend);
    json& t = run["times_ms"][key];
    t["repeats"] = medians;
    t["interval"] = {*std::min_element(medians.begin(), medians.end()),
                     *std::max_element(medians.begin(), medians.end())};
  }
  run["repeats_started_s"] = json::array();
  for (const FrameMedians& m : repeats) run["repeats_started_s"].push_back(m.started);
}

json recorded_parameters(const RunOptions& used) {
  json parameters = {{"tile_units", "sub-image pixels"}};  // of tile and cluster_tile
  for (const Parameter& p : slc::parameters()) {
    json v = value_of(used, p);
    if (v.is_object())
      parameters.update(v);  // the resolution: width and height
    else
      parameters[p.key] = v;
  }
  return parameters;
}

json failed_record(const RunOptions& given, const std::string& why) {
  return {{"scene", given.scene},
          {"backend", given.backends[0]},
          {"status", "failed"},
          {"error_message", why},
          {"config_id", config_id(given)}};
}

json run_record(const RunConfig& config, size_t backend, const Rendered& r) {
  const Scene& scene = *config.scene;
  json run;
  run["scene"] = scene.name;
  run["scene_path"] = scene.path;
  run["backend"] = config.backends[backend];
  run["status"] = "ok";
  if (!config.ids.empty()) run["config_id"] = config.ids[backend];
  run["parameters"] = recorded_parameters(config.used);
  if (scene.animation) {
    json targets = json::array();
    for (const Track& t : scene.animation->tracks) targets.push_back(t.name);
    run["animation"] = {
        {"duration", scene.animation->duration}, {"frame_step", scene.animation->frame_step}, {"targets", targets}};
  }
  run["passes"] = r.passes;
  json owners = json::object();
  for (auto& [pass, owner] : r.owners)
    owners[pass] = owner == PassOwner::Backend ? "backend" : owner == PassOwner::Copy ? "copy" : "frontend";
  run["pass_owners"] = owners;
  run["pipelines"] = r.pipelines;
  json times = json::object();
  for (auto& pass : r.passes) {
    std::vector<double> v;
    for (auto& t : r.frame_times) v.push_back(t.at(pass));
    times[pass] = time_stats(v);
  }
  auto [frame_total, backend_total] = frame_totals(r);
  times["frame"] = time_stats(frame_total);
  times["backend"] = time_stats(backend_total);
  run["times_ms"] = times;
  run["frame_times_ms"] = frame_total;
  json frames = json::array();
  for (size_t k = 0; k < r.frames.size(); ++k) {
    const FrameRecord& fr = r.frames[k];
    json t(r.frame_times[k]);
    t["frame"] = frame_total[k], t["backend"] = backend_total[k];
    json rec = {{"time", fr.time},
                {"seed", fr.seed},
                {"times_ms", t},
                {"vpls",
                 {{"generated", fr.vpls.vpls},
                  {"diffuse", fr.vpls.diffuse},
                  {"glossy", fr.vpls.glossy},
                  {"texels_dropped", fr.vpls.texels_dropped}}}};
    if (fr.stats) rec["stats"] = stats_json(*fr.stats);
    frames.push_back(rec);
  }
  run["frames"] = frames;
  run["vpls"] = {{"generated", r.vpls.vpls},
                 {"diffuse", r.vpls.diffuse},
                 {"glossy", r.vpls.glossy},
                 {"texels_dropped", r.vpls.texels_dropped},
                 {"slots", config.frame.effects.diffuse || config.frame.effects.glossy
                               ? vpl_slots(config.frame.settings, config.frame.effects)
                               : 0}};
  run["stats"] = stats_json(r.stats);
  run["memory_bytes"] = {{"frontend", r.frontend_memory}, {"backend", r.backend_memory}};
  run["backend_report"] = r.report;
  return run;
}

}  // namespace slc
