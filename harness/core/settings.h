// What a frame is rendered with, as plain values (no Vulkan): the frame settings and the effects
// the front end and the record share, and the text forms the parameter table checks.
#pragma once
#include "config.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace slc {

struct Effects {
  bool direct = true, diffuse = true, glossy = true;  // glossy: GGX VPLs and their ellipsoids
};

// A frame's settings. A scene's defaults are one (Scene::defaults: these values where its file is
// silent); a run's are its parameters over them (bench/options.h: resolve).
struct FrameSettings {
  int width = 640, height = 360, rsm = 256, interleave = 8;
  float delta = 5e-4f;  // the error bound (parameter error_bound), irradiance units (W/m^2 in metre scenes)
  float dmin = 0.01f;   // distance clamp, scene units
  uint32_t seed = 1;
  bool fixed_range = false;                // --range fixed
  uint32_t bounds = SLC_BOUNDS_ELLIPSOID;  // --bounds: SLC_BOUNDS_*
};

// Effect NAMES (direct, diffuse, glossy) as Effects; FIELD names the option or scene field of an
// unknown one in the message. The one check of effect names.
Effects parse_effects(const std::vector<std::string>& names, const std::string& field);
// "direct,diffuse,glossy" or the part of it that E renders, in that order.
std::string effect_names(const Effects& e);
// "a,b,c" as {"a", "b", "c"}.
std::vector<std::string> split_commas(const std::string& text);
// "WxH" with positive integers; FIELD names the option or plan field in the message.
std::pair<int, int> parse_resolution(const std::string& text, const std::string& field);

}  // namespace slc
