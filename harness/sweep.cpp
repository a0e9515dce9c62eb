#include "sweep.h"
#include "error.h"
#include "images.h"
#include "reference_cache.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <set>

namespace slc {

using nlohmann::json;

static const std::set<std::string> kPlanKeys{"description", "scenes",      "backends", "error_bounds", "rsm",
                                             "alphas",      "ranges",      "bounds",   "resolutions",  "interleave",
                                             "seeds",       "bias_seeds",  "frames",   "warmup",       "tile",
                                             "cluster_tile", "cluster_slices", "errors",
                                             "time",         "time_step",   "per_frame_stats"};

template <class T> static std::vector<T> axis(const json& plan, const std::string& path, const char* key, std::vector<T> fallback) {
  if (!plan.contains(key)) return fallback;
  const json& v = plan[key];
  if (!v.is_array() || v.empty()) throw Error(fmt::format("{}: {}: {}: must be a non-empty array", path, key, v.dump()));
  std::vector<T> out;
  for (size_t i = 0; i < v.size(); ++i) {
    try {
      out.push_back(v[i].get<T>());
    } catch (const json::exception&) {
      throw Error(fmt::format("{}: {}[{}]: {}: wrong type", path, key, i, v[i].dump()));
    }
  }
  return out;
}

static int integer(const json& plan, const std::string& path, const char* key, int fallback, int min) {
  if (!plan.contains(key)) return fallback;
  const json& v = plan[key];
  if (!v.is_number_integer() || v.get<int>() < min)
    throw Error(fmt::format("{}: {}: {}: must be an integer >= {}", path, key, v.dump(), min));
  return v.get<int>();
}

// One product of axes; PATH names it in messages ("plan.json" or "plan.json: parts[2]").
static std::vector<RunOptions> expand_product(const json& plan, const std::string& path) {
  if (!plan.is_object()) throw Error(fmt::format("{}: a plan is a JSON object", path));
  for (auto& [key, value] : plan.items())
    if (!kPlanKeys.count(key)) throw Error(fmt::format("{}: {}: unknown field", path, key));
  if (!plan.contains("scenes")) throw Error(fmt::format("{}: scenes: missing field", path));

  auto scenes = axis<std::string>(plan, path, "scenes", {});
  auto backends = axis<std::string>(plan, path, "backends", {"all"});
  if (backends == std::vector<std::string>{"all"}) backends = backend_names();
  for (auto& b : backends) {
    auto known = backend_names();
    if (std::find(known.begin(), known.end(), b) == known.end())
      throw Error(fmt::format("{}: backends: {}: unknown backend", path, b));
  }
  auto deltas = axis<json>(plan, path, "error_bounds", {nullptr});
  auto rsms = axis<json>(plan, path, "rsm", {nullptr});
  auto alphas = axis<json>(plan, path, "alphas", {nullptr});
  auto ranges = axis<std::string>(plan, path, "ranges", {"stochastic"});
  auto bounds = axis<std::string>(plan, path, "bounds", {"ellipsoid"});
  auto resolutions = axis<json>(plan, path, "resolutions", {nullptr});
  auto interleaves = axis<json>(plan, path, "interleave", {nullptr});
  auto seeds = axis<uint32_t>(plan, path, "seeds", {1});

  RunOptions base;
  base.frames = integer(plan, path, "frames", 5, 1);
  base.warmup = integer(plan, path, "warmup", 1, 0);
  base.seeds = integer(plan, path, "bias_seeds", 1, 1);
  base.backend.tile = uint32_t(integer(plan, path, "tile", 0, 0));
  base.backend.cluster_tile = uint32_t(integer(plan, path, "cluster_tile", 16, 1));
  base.backend.cluster_slices = uint32_t(integer(plan, path, "cluster_slices", 16, 1));
  if (plan.contains("errors")) {
    if (!plan["errors"].is_boolean()) throw Error(fmt::format("{}: errors: {}: must be true or false", path, plan["errors"].dump()));
    base.errors = plan["errors"].get<bool>();
  }
  // One timeline for the whole plan.
  auto seconds = [&](const char* key, double min) {
    const json& v = plan[key];
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < min)
      throw Error(fmt::format("{}: {}: {}: must be a finite number{}", path, key, v.dump(), min > -1e300 ? " >= 0" : ""));
    return v.get<double>();
  };
  if (plan.contains("time")) base.time = seconds("time", -HUGE_VAL);
  if (plan.contains("time_step")) base.time_step = seconds("time_step", 0);
  if (plan.contains("per_frame_stats")) {
    if (!plan["per_frame_stats"].is_boolean())
      throw Error(fmt::format("{}: per_frame_stats: {}: must be true or false", path, plan["per_frame_stats"].dump()));
    base.per_frame_stats = plan["per_frame_stats"].get<bool>();
  }

  auto positive = [&](const json& v, const char* key, bool integral) {
    if (v.is_null()) return;
    if (!v.is_number() || (integral && !v.is_number_integer()) || !(v.get<double>() > 0) || !std::isfinite(v.get<double>()))
      throw Error(fmt::format("{}: {}: {}: must be a positive {}", path, key, v.dump(), integral ? "integer" : "number"));
  };
  std::vector<RunOptions> runs;
  for (auto& scene : scenes)
    for (auto& res : resolutions)
      for (auto& rsm : rsms)
        for (auto& n : interleaves)
          for (auto& alpha : alphas)
            for (auto& delta : deltas)
              for (auto& range : ranges)
                for (auto& bound : bounds)
                  for (auto seed : seeds)
                    for (auto& backend : backends) {
                      RunOptions o = base;
                      o.scene = scene;
                      o.backends = {backend};
                      if (!res.is_null())
                        std::tie(o.width, o.height) =
                            parse_resolution(res.is_string() ? res.get<std::string>() : res.dump(), path + ": resolutions");
                      positive(rsm, "rsm", true), positive(n, "interleave", true);
                      positive(alpha, "alphas", false), positive(delta, "error_bounds", false);
                      if (!rsm.is_null()) o.rsm = rsm.get<int>();
                      if (!n.is_null()) o.interleave = n.get<int>();
                      if (!alpha.is_null()) o.alpha = alpha.get<float>();
                      if (!delta.is_null()) o.error_bound = delta.get<float>();
                      if (range != "stochastic" && range != "fixed")
                        throw Error(fmt::format("{}: ranges: {}: must be stochastic or fixed", path, range));
                      if (bound != "ellipsoid" && bound != "sphere")
                        throw Error(fmt::format("{}: bounds: {}: must be ellipsoid or sphere", path, bound));
                      o.range = range, o.bounds = bound, o.seed = seed;
                      runs.push_back(o);
                    }
  return runs;
}

static std::string config_id(const RunOptions& o);

// A plan is one product of axes, or "parts": several, each a plan whose absent fields are the
// top level's (so shared settings are written once).
std::vector<RunOptions> expand_plan(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw Error(fmt::format("{}: cannot open the plan", path));
  json plan;
  try {
    plan = json::parse(file);
  } catch (const json::parse_error& e) {
    throw Error(fmt::format("{}: malformed JSON: {}", path, e.what()));
  }
  if (!plan.is_object() || !plan.contains("parts")) return expand_product(plan, path);
  const json parts = plan["parts"];
  if (!parts.is_array() || parts.empty()) throw Error(fmt::format("{}: parts: must be a non-empty array", path));
  plan.erase("parts");
  std::vector<RunOptions> runs;
  std::set<std::string> ids;
  for (size_t i = 0; i < parts.size(); ++i) {
    std::string where = fmt::format("{}: parts[{}]", path, i);
    if (!parts[i].is_object() || parts[i].contains("parts"))
      throw Error(fmt::format("{}: must be a plan object without parts of its own", where));
    json merged = plan;
    merged.update(parts[i]);
    for (RunOptions& o : expand_product(merged, where)) {
      if (!ids.insert(config_id(o)).second)  // --resume could not tell the two apart
        throw Error(fmt::format("{}: {}: a configuration of an earlier part again", where, config_id(o)));
      runs.push_back(std::move(o));
    }
  }
  return runs;
}

// What identifies a run across an interrupted sweep and its resumption.
static std::string config_id(const RunOptions& o) {
  auto opt = [](const auto& v) { return v ? fmt::format("{}", *v) : std::string("default"); };
  return fmt::format("{}|{}|{}x{}|rsm{}|n{}|alpha{}|delta{}|{}|{}|seed{}", o.scene, o.backends[0], opt(o.width),
                     opt(o.height), opt(o.rsm), opt(o.interleave), opt(o.alpha), opt(o.error_bound), o.range, o.bounds,
                     o.seed);
}

int sweep(Device& device, const SweepOptions& s) {
  std::vector<RunOptions> runs = expand_plan(s.plan);
  json results = results_header(device);
  std::ifstream plan_file(s.plan);
  results["plan"] = {{"path", s.plan}, {"definition", json::parse(plan_file)}};
  std::set<std::string> done;
  if (s.resume && std::filesystem::exists(s.out)) {
    std::ifstream file(s.out);
    try {
      json previous = json::parse(file);
      for (auto& r : previous.at("runs")) {
        done.insert(r.at("config_id").get<std::string>());
        results["runs"].push_back(r);
      }
    } catch (const json::exception& e) {
      throw Error(fmt::format("{}: --resume: not a results file of a sweep: {}", s.out, e.what()));
    }
  }
  set_reference_cache(std::filesystem::path(s.out).parent_path().string() + "/cache");
  int failed = 0;
  auto start = std::chrono::steady_clock::now();
  size_t ran = 0, todo = 0;
  for (auto& o : runs) todo += !done.count(config_id(o));
  for (size_t i = 0; i < runs.size(); ++i) {
    RunOptions o = runs[i];
    std::string id = config_id(o);
    if (done.count(id)) continue;
    double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    double eta = ran ? elapsed / double(ran) * double(todo - ran) : 0;
    fmt::print(stderr, "[{}/{}] {}  elapsed {:.0f}s  ETA {:.0f}s\n", i + 1, runs.size(), id, elapsed, eta);
    o.assets = s.assets;
    o.images = s.images.empty() ? "" : fmt::format("{}/{:04}", s.images, i);
    json record;
    try {
      record = run_all(device, o).at(0);
    } catch (const Error& e) {
      ++failed;
      fmt::print(stderr, "  failed: {}\n", e.what());
      record = {{"scene", o.scene}, {"backend", o.backends[0]}, {"status", "failed"}, {"error_message", e.what()}};
    }
    record["config_id"] = id;
    results["runs"].push_back(record);
    write_file_atomic(s.out, results.dump(2) + "\n");
    ++ran;
  }
  if (runs.empty() || todo == 0) write_file_atomic(s.out, results.dump(2) + "\n");
  return failed;
}

} // namespace slc
