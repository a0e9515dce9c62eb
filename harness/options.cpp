#include "options.h"
#include "error.h"
#include "render.h"

#include <cmath>
#include <cstdio>
#include <fmt/core.h>
#include <map>

namespace slc {

Scene prepare_scene(const RunOptions& o) { return prepare_scene(load_scene(o.scene, o.assets), o); }

Scene prepare_scene(Scene scene, const RunOptions& o) {
  if (o.alpha) {
    if (!(*o.alpha > 0 && *o.alpha <= 1))
      throw Error(fmt::format("--alpha: {}: must be in (0, 1] (the GGX bound needs D to decrease with angle)", *o.alpha));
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
  if (o.range != "stochastic" && o.range != "fixed")
    throw Error(fmt::format("--range: {}: must be stochastic or fixed", o.range));
  if (o.bounds != "ellipsoid" && o.bounds != "sphere")
    throw Error(fmt::format("--bounds: {}: must be ellipsoid or sphere", o.bounds));
  s.fixed_range = o.range == "fixed";
  s.sphere_bounds = o.bounds == "sphere";
  return s;
}

static Effects parse_effects(const std::vector<std::string>& names, const std::string& field) {
  Effects e{false, false, false};
  for (const std::string& item : names) {
    if (item == "direct") e.direct = true;
    else if (item == "diffuse") e.diffuse = true;
    else if (item == "glossy") e.glossy = true;
    else throw Error(fmt::format("{}: {}: unknown effect (direct, diffuse, glossy)", field, item));
  }
  return e;
}

Effects effects_for(const Scene& scene, const RunOptions& o) {
  if (!o.effects.empty()) {
    std::vector<std::string> items;
    size_t start = 0;
    while (true) {
      size_t end = o.effects.find(',', start);
      items.push_back(o.effects.substr(start, end == std::string::npos ? std::string::npos : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    return parse_effects(items, "--effects");
  }
  if (!scene.effects.empty()) return parse_effects(scene.effects, scene.path + ": effects");
  Effects e;
  e.diffuse = has_diffuse(scene);
  e.glossy = has_glossy(scene);
  return e;
}

std::pair<int, int> parse_resolution(const std::string& text, const std::string& field) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
    throw Error(fmt::format("{}: {}: expected WxH with positive integers, e.g. 640x360", field, text));
  return {w, h};
}

void check_options(const std::vector<RunOptions>& runs) {
  std::map<std::string, Scene> loaded;  // each scene file is read once
  for (const RunOptions& o : runs) {
    for (const std::string& b : o.backends)
      for (const std::string& name : b == "all" ? backend_names() : std::vector<std::string>{b})
        check_backend(name, o.backend);
    check_frames(o.frames, o.warmup, o.time, o.time_step.value_or(0.0));
    if (o.seeds < 1) throw Error(fmt::format("--seeds: {}: must be >= 1", o.seeds));
    std::string key = o.scene + "\n" + o.assets;
    if (!loaded.count(key)) loaded.emplace(key, load_scene(o.scene, o.assets));
    Scene scene = prepare_scene(loaded.at(key), o);
    effects_for(scene, o);
    check_settings(frame_settings(scene, o));
    if (scene.vertices.empty()) throw Error(fmt::format("{}: the scene has no triangles", scene.path));
  }
}

} // namespace slc
