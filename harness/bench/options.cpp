#include "options.h"
#include "backend.h"
#include "error.h"
#include "parameters.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fmt/core.h>
#include <fmt/ranges.h>
#include <map>
#include <set>

namespace slc {

using nlohmann::json;

const Scene& SceneFiles::get(const std::string& scene, const std::string& assets) {
  std::string key = scene + "\n" + assets;
  auto it = loaded.find(key);
  if (it == loaded.end()) it = loaded.emplace(key, std::make_shared<const Scene>(load_scene(scene, assets))).first;
  return *it->second;
}

std::shared_ptr<const Scene> SceneFiles::prepared(const RunOptions& o) {
  get(o.scene, o.assets);
  std::string key = o.scene + "\n" + o.assets;
  if (!o.alpha) return loaded.at(key);
  std::string with_alpha = fmt::format("{}\nalpha {}", key, *o.alpha);
  auto it = loaded.find(with_alpha);
  if (it != loaded.end()) return it->second;
  Scene scene = *loaded.at(key);
  for (auto& m : scene.materials)
    if (std::max({m.f0.x, m.f0.y, m.f0.z}) > 0) m.alpha = *o.alpha;
  return loaded.emplace(with_alpha, std::make_shared<const Scene>(std::move(scene))).first->second;
}

// The scene, the backend, and every axis by its tag: "cornell-box|tiled|640x360|rsm128|n8|..."
// ("default" where the plan leaves it to the scene). Numbers print as their RunOptions fields
// (floats as floats), so the ids of earlier results stay the same.
std::string config_id(const RunOptions& o) {
  std::string id = o.scene + "|" + o.backends[0];
  for (const Parameter& p : parameters()) {
    if (!p.axis) continue;
    json v = value_of(o, p);
    std::string text = v.is_null()                   ? "default"
                       : v.is_string()               ? v.get<std::string>()
                       : v.is_object()               ? fmt::format("{}x{}", int(v["width"]), int(v["height"]))
                       : p.rule.kind == Rule::Number ? fmt::format("{}", v.get<float>())
                                                     : v.dump();
    if (v.is_null() && p.rule.kind == Rule::Resolution) text = "defaultxdefault";
    id += "|" + std::string(p.axis) + text;
  }
  // The backend's own options off their defaults (backends_json's: not a resolved tile side), as the
  // report names its methods: a variant of the backend is a configuration of its own.
  static const json backends = backends_json();
  for (const json& b : backends)
    if (b["name"] == o.backends[0])
      for (const auto& [key, fallback] : b["defaults"].items())
        if (o.backend.is_object() && o.backend.contains(key) && o.backend[key] != fallback)
          id += "|" + key + "=" +
                (o.backend[key].is_string() ? o.backend[key].get<std::string>() : o.backend[key].dump());
  return id;
}

std::string ReferenceId::text() const {
  const FrameSettings& s = settings;
  std::string t =
      fmt::format("{}|{}x{}|rsm{}|dmin{}|{}{}{}|alpha{}|t{}", scene, s.width, s.height, s.rsm, s.dmin, effects.direct,
                  effects.diffuse, effects.glossy, alpha ? fmt::format("{}", *alpha) : "scene", time);
  return s.interleave > 1 ? fmt::format("{}|n{}", t, s.interleave) : t;
}

double ReferenceId::work() const {
  const FrameSettings& s = settings;
  return double(s.width) * s.height * double(vpl_slots(s, effects)) / (s.interleave * s.interleave);
}

Effects scene_effects(const Scene& scene) {
  if (!scene.effects.empty()) return parse_effects(scene.effects, scene.path + ": effects");
  Effects e;
  e.diffuse = has_diffuse(scene);
  e.glossy = has_glossy(scene);
  return e;
}

RunConfig resolve(std::shared_ptr<const Scene> scene, const RunOptions& given) {
  FrameSettings s = scene->defaults;
  s.width = given.width.value_or(s.width), s.height = given.height.value_or(s.height);
  s.rsm = given.rsm.value_or(s.rsm), s.interleave = given.interleave.value_or(s.interleave);
  s.delta = given.error_bound.value_or(s.delta), s.dmin = given.dmin.value_or(s.dmin);
  s.seed = given.seed;
  s.fixed_range = given.range == "fixed";
  s.bounds = given.bounds == "sphere"     ? SLC_BOUNDS_SPHERE
             : given.bounds == "spheroid" ? SLC_BOUNDS_SPHEROID
                                          : SLC_BOUNDS_ELLIPSOID;
  Effects e = given.effects.empty() ? scene_effects(*scene)
                                    : parse_effects(split_commas(given.effects), "--effects");  // checked by the table
  double step = given.time_step.value_or(scene->animation ? scene->animation->frame_step : 0.0);
  RunConfig c;
  c.frame = frame_config(s, e, given.backend, {given.frames, given.warmup, given.time, step, given.per_frame_stats});
  RunOptions& used = c.used = given;
  used.width = s.width, used.height = s.height, used.rsm = s.rsm, used.interleave = s.interleave;
  used.error_bound = s.delta, used.dmin = s.dmin, used.time_step = step;
  used.effects = effect_names(e);
  used.backend = c.frame.backend;
  c.scene = std::move(scene);
  c.backends = given.backends == std::vector<std::string>{"all"} ? backend_names() : given.backends;
  if (given.in_plan)
    for (const std::string& b : c.backends) {
      RunOptions one = given;
      one.backends = {b};
      c.ids.push_back(config_id(one));
    }
  FrameSettings exact = s;  // rendered with the run's settings but for the interleave (reference_cache.h)
  exact.interleave = 1;
  c.references.push_back({given.scene, given.alpha, given.time, exact, e});
  if (s.interleave > 1) c.references.push_back({given.scene, given.alpha, given.time, s, e});
  return c;
}

RunConfig resolve(const RunOptions& given, SceneFiles* files) {
  SceneFiles here;
  return resolve((files ? *files : here).prepared(given), given);
}

// An effect asked for that no triangle's material has the lobe of: it would compute nothing and
// report an error of 0. A warning (once per scene and effects) naming the scene's materials.
static void warn_unproducible(const Scene& scene, const Effects& e, std::set<std::string>& warned) {
  std::string missing = effect_names({false, e.diffuse && !has_diffuse(scene), e.glossy && !has_glossy(scene)});
  if (missing.empty() || !warned.insert(scene.path + "|" + missing).second) return;
  std::vector<std::string> materials;
  for (const Material& m : scene.materials) {
    bool diffuse = std::max({m.diffuse.x, m.diffuse.y, m.diffuse.z}) > 0,
         glossy = std::max({m.f0.x, m.f0.y, m.f0.z}) > 0;
    materials.push_back(fmt::format("{} ({})", m.name,
                                    diffuse && glossy ? "diffuse, glossy"
                                    : diffuse         ? "diffuse"
                                    : glossy          ? "glossy"
                                                      : "black"));
  }
  fmt::print(stderr, "slcbench: warning: {}: effect {}: no triangle of the scene has such a material (materials: {})\n",
             scene.path, missing, fmt::join(materials, ", "));
}

std::vector<RunConfig> check_options(const std::vector<RunOptions>& runs, SceneFiles* files) {
  SceneFiles here;
  SceneFiles& scenes = files ? *files : here;
  std::set<std::string> warned;
  std::vector<RunConfig> configs;
  for (const RunOptions& o : runs) {
    for (const std::string& b : o.backends)
      if (b != "all") check_backend(b);
    RunConfig c = resolve(scenes.prepared(o), o);
    const Scene& scene = *c.scene;  // its values checked by the parameter table and the scene's reader
    if (!scene.vertices.empty()) warn_unproducible(scene, c.frame.effects, warned);
    if (scene.vertices.empty()) throw Error(fmt::format("{}: the scene has no triangles", scene.path));
    configs.push_back(std::move(c));
  }
  return configs;
}

}  // namespace slc
