#include "options.h"
#include "error.h"
#include "render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fmt/core.h>
#include <fmt/ranges.h>
#include <map>
#include <set>

namespace slc {

const Scene& SceneFiles::get(const std::string& scene, const std::string& assets) {
  std::string key = scene + "\n" + assets;
  auto it = loaded.find(key);
  return it != loaded.end() ? it->second : loaded.emplace(key, load_scene(scene, assets)).first->second;
}

Scene prepare_scene(const RunOptions& o) { return prepare_scene(load_scene(o.scene, o.assets), o); }

Scene prepare_scene(Scene scene, const RunOptions& o) {
  if (o.alpha) {
    for (auto& m : scene.materials)
      if (std::max({m.f0.x, m.f0.y, m.f0.z}) > 0) m.alpha = *o.alpha;
  }
  return scene;
}

FrameSettings frame_settings(const Scene& scene, const RunOptions& o) {
  const RenderSettings& d = scene.defaults;
  FrameSettings s;
  s.width = o.width.value_or(d.width);
  s.height = o.height.value_or(d.height);
  s.rsm = o.rsm.value_or(d.rsm);
  s.interleave = o.interleave.value_or(d.interleave);
  s.delta = o.error_bound.value_or(d.error_bound);
  s.dmin = o.dmin.value_or(d.dmin);
  s.seed = o.seed;
  s.fixed_range = o.range == "fixed";
  s.sphere_bounds = o.bounds == "sphere";
  return s;
}

Effects effects_for(const Scene& scene, const RunOptions& o) {
  if (!o.effects.empty()) {
    return parse_effects(split_commas(o.effects), "--effects");  // checked by the parameter table
  }
  if (!scene.effects.empty()) return parse_effects(scene.effects, scene.path + ": effects");
  Effects e;
  e.diffuse = has_diffuse(scene);
  e.glossy = has_glossy(scene);
  return e;
}

RunOptions resolved_options(const Scene& scene, RunOptions o) {
  FrameSettings s = frame_settings(scene, o);
  Effects e = effects_for(scene, o);
  o.width = s.width, o.height = s.height, o.rsm = s.rsm, o.interleave = s.interleave;
  o.error_bound = s.delta, o.dmin = s.dmin;
  o.time_step = o.time_step.value_or(scene.animation ? scene.animation->frame_step : 0.0);
  o.effects = effect_names(e);
  o.backend = backend_options(o.backend, frame_layout(s, e));
  return o;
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

void check_options(const std::vector<RunOptions>& runs, SceneFiles* files) {
  SceneFiles here;
  SceneFiles& scenes = files ? *files : here;
  std::set<std::string> warned;
  for (const RunOptions& o : runs) {
    for (const std::string& b : o.backends)
      if (b != "all") check_backend(b);
    Scene scene = prepare_scene(scenes.get(o.scene, o.assets), o);
    check_settings(frame_settings(scene, resolved_options(scene, o)));
    if (!scene.vertices.empty()) warn_unproducible(scene, effects_for(scene, o), warned);
    if (scene.vertices.empty()) throw Error(fmt::format("{}: the scene has no triangles", scene.path));
  }
}

}  // namespace slc
