#include "parameters.h"
#include "error.h"
#include "options.h"

#include <fmt/core.h>

namespace slc {

using nlohmann::json;

namespace {
// The set and get of a RunOptions field F, plain or optional (not given: null).
template <class T>
void assign(T& field, const json& v) {
  field = v.get<T>();
}
template <class T>
void assign(std::optional<T>& field, const json& v) {
  field = v.get<T>();
}
template <class T>
json as_json(const T& field) {
  return json(field);
}
template <class T>
json as_json(const std::optional<T>& field) {
  return field ? json(*field) : json();
}
template <auto F>
void set_field(RunOptions& o, const json& v) {
  assign(o.*F, v);
}
template <auto F>
json get_field(const RunOptions& o) {
  return as_json(o.*F);
}

// The front end's parameters. Axes come first, in the order a plan's product nests them (the
// scene outermost, the backend innermost), so runs keep one order; then the plan-wide values.
// One row per parameter reads better than clang-format's one field per line.
// clang-format off
const std::vector<Parameter> kFrontend = {
    {"resolution", "--resolution", "resolutions", "", {.kind = Rule::Resolution, .min = 1}, nullptr,
     "image size in pixels (default: the scene's)",
     [](RunOptions& o, const json& v) { std::tie(o.width, o.height) = parse_resolution(v, "resolution"); },
     [](const RunOptions& o) { return o.width ? json{{"width", *o.width}, {"height", *o.height}} : json(); }},
    {"rsm", "--rsm", "rsm", "rsm", {.kind = Rule::Integer, .min = 1, .max = kIntMax}, nullptr,
     "RSM side: N x N texels, up to 2 VPLs each (default: the scene's)",
     set_field<&RunOptions::rsm>, get_field<&RunOptions::rsm>},
    {"interleave", "--interleave", "interleave", "n", {.kind = Rule::Integer, .min = 1, .max = kIntMax}, nullptr,
     "N: N x N interleaved sampling, 1 turns it off (default: the scene's)",
     set_field<&RunOptions::interleave>, get_field<&RunOptions::interleave>},
    {"alpha", "--alpha", "alphas", "alpha", {.kind = Rule::Number, .min = 0, .max = 1, .above_min = true}, nullptr,
     "override the GGX alpha of every glossy material, in (0, 1] (the GGX bound needs D to decrease with angle) "
     "(default: the materials')",
     set_field<&RunOptions::alpha>, get_field<&RunOptions::alpha>},
    {"error_bound", "--error-bound", "error_bounds", "delta", {.kind = Rule::Number, .min = 0, .above_min = true},
     nullptr,
     "delta, in irradiance units (W/m^2 for metre scenes) (default: the scene's)",
     set_field<&RunOptions::error_bound>, get_field<&RunOptions::error_bound>},
    {"range", "--range", "ranges", "", {.kind = Rule::Text, .choices = {"stochastic", "fixed"}}, "stochastic",
     "stochastic (Russian roulette, unbiased) | fixed (conventional culling, biased)",
     set_field<&RunOptions::range>, get_field<&RunOptions::range>},
    {"bounds", "--bounds", "bounds", "", {.kind = Rule::Text, .choices = {"ellipsoid", "spheroid", "sphere"}},
     "ellipsoid",
     "ellipsoid (the paper's spheroid narrowed out of the plane of incidence) | spheroid (the paper's) | sphere "
     "(glossy VPL volumes)",
     set_field<&RunOptions::bounds>, get_field<&RunOptions::bounds>},
    {"seed", "--seed", "seeds", "seed", {.kind = Rule::Integer, .min = 0, .max = 4294967295.0}, 1,
     "seed of xi (of frame 0; frame k > 0 gets a hash of seed and k)",
     set_field<&RunOptions::seed>, get_field<&RunOptions::seed>},

    {"dmin", "--dmin", "dmin", nullptr, {.kind = Rule::Number, .min = 0, .above_min = true}, nullptr,
     "distance clamp in scene units (default: the scene's)",
     set_field<&RunOptions::dmin>, get_field<&RunOptions::dmin>},
    {"effects", "--effects", "effects", nullptr, {.kind = Rule::EffectList}, nullptr,
     "comma list of direct, diffuse, glossy (default: what the scene's materials call for)",
     [](RunOptions& o, const json& v) { o.effects = v; },
     [](const RunOptions& o) { return o.effects.empty() ? json() : json(split_commas(o.effects)); }},
    {"frames", "--frames", "frames", nullptr, {.kind = Rule::Integer, .min = 1, .max = kIntMax}, 5,
     "timed frames",
     set_field<&RunOptions::frames>, get_field<&RunOptions::frames>},
    {"warmup", "--warmup", "warmup", nullptr, {.kind = Rule::Integer, .min = 0, .max = kIntMax}, 1,
     "untimed frames first",
     set_field<&RunOptions::warmup>, get_field<&RunOptions::warmup>},
    {"repeats", "--repeats", "repeats", nullptr, {.kind = Rule::Integer, .min = 1, .max = kIntMax}, 1,
     "R: time the warm-up and timed frames R times, round r timing every backend of the run (in a sweep: every "
     "method of the comparison) in turn (times_ms.backend.repeats: each round's median; interval: their min and max; "
     "repeats_started_s: when each began)",
     set_field<&RunOptions::repeats>, get_field<&RunOptions::repeats>},
    {"seeds", "--bias-seeds", "bias_seeds", nullptr, {.kind = Rule::Integer, .min = 1, .max = kIntMax}, 1,
     "K > 1: also the error of the K-seed mean for K = 1, 2, 4, ... (--seeds: its old spelling, deprecated)",
     set_field<&RunOptions::seeds>, get_field<&RunOptions::seeds>},
    {"errors", "--no-errors", "errors", nullptr, {.kind = Rule::Flag}, true,
     "skip the exact (and the interleaved) reference and the error metrics (plan: \"errors\": false)",
     set_field<&RunOptions::errors>, get_field<&RunOptions::errors>},
    {"time", "--time", "time", nullptr, {.kind = Rule::Number}, 0.0,
     "seconds: instant of the first timed frame (animated scenes)",
     set_field<&RunOptions::time>, get_field<&RunOptions::time>},
    {"time_step", "--time-step", "time_step", nullptr, {.kind = Rule::Number, .min = 0}, nullptr,
     "seconds between timed frames (default: the scene's frame_step, static: 0)",
     set_field<&RunOptions::time_step>, get_field<&RunOptions::time_step>},
    {"per_frame_stats", "--per-frame-stats", "per_frame_stats", nullptr, {.kind = Rule::Flag}, false,
     "a stats frame (VPLs/pixel) after every timed frame",
     set_field<&RunOptions::per_frame_stats>, get_field<&RunOptions::per_frame_stats>},
};
// clang-format on

}  // namespace

const std::vector<Parameter>& frontend_parameters() { return kFrontend; }

const std::vector<Parameter>& parameters() {
  static const std::vector<Parameter> all = [] {
    std::vector<Parameter> rows = kFrontend;
    for (const Parameter& p : backend_parameters()) rows.push_back(p);
    return rows;
  }();
  return all;
}

void apply(RunOptions& o, const Parameter& p, const json& value) {
  if (p.set)
    p.set(o, value);
  else
    o.backend[p.key] = value;
}

json value_of(const RunOptions& o, const Parameter& p) {
  if (p.get) return p.get(o);
  return o.backend.is_object() && o.backend.contains(p.key) ? o.backend[p.key] : json();
}

json parameters_json() {
  static const std::map<Rule::Kind, const char*> kinds{
      {Rule::Integer, "integer"}, {Rule::Number, "number"},         {Rule::Text, "text"},
      {Rule::Flag, "flag"},       {Rule::Resolution, "resolution"}, {Rule::EffectList, "effects"}};
  json rows = json::array();
  for (const Parameter& p : parameters()) {
    json row = {{"key", p.key},
                {"flag", p.flag},
                {"plan", p.plan},
                {"axis", p.axis != nullptr},
                {"kind", kinds.at(p.rule.kind)},
                {"accepts", accepted(p.rule)},
                {"default", p.fallback},
                {"help", p.help},
                {"owner", p.set ? "frontend" : "backend"}};
    if (p.rule.min > -HUGE_VAL) row[p.rule.above_min ? "exclusive_minimum" : "minimum"] = p.rule.min;
    if (p.rule.max < kIntMax) row["maximum"] = p.rule.max;
    if (!p.rule.choices.empty()) row["choices"] = p.rule.choices;
    if (p.resolve) row["resolved"] = true;  // the backend turns the default into the value it uses
    rows.push_back(row);
  }
  return rows;
}

}  // namespace slc
