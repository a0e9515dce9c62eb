#include "settings.h"
#include "error.h"

#include <algorithm>
#include <cstdio>
#include <fmt/core.h>
#include <fmt/ranges.h>

namespace slc {

Effects parse_effects(const std::vector<std::string>& names, const std::string& field) {
  Effects e{false, false, false};
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& item = names[i];
    if (std::find(names.begin(), names.begin() + i, item) != names.begin() + i)
      throw Error(fmt::format("{}: {}: {} given twice", field, fmt::join(names, ","), item));
    if (item == "direct")
      e.direct = true;
    else if (item == "diffuse")
      e.diffuse = true;
    else if (item == "glossy")
      e.glossy = true;
    else
      throw Error(fmt::format("{}: {}: unknown effect (direct, diffuse, glossy)", field, item));
  }
  return e;
}

std::string effect_names(const Effects& e) {
  std::string names;
  for (auto [on, name] : {std::pair{e.direct, "direct"}, {e.diffuse, "diffuse"}, {e.glossy, "glossy"}})
    if (on) names += (names.empty() ? "" : ",") + std::string(name);
  return names;
}

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> items;
  for (size_t start = 0, end = 0; end != std::string::npos; start = end + 1)
    items.push_back(text.substr(start, (end = text.find(',', start)) == std::string::npos ? end : end - start));
  return items;
}

std::pair<int, int> parse_resolution(const std::string& text, const std::string& field) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X') || w <= 0 || h <= 0)
    throw Error(fmt::format("{}: {}: expected WxH with positive integers, e.g. 640x360", field, text));
  return {w, h};
}

}  // namespace slc
