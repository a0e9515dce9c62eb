#include "parameter.h"
#include "error.h"
#include "settings.h"

#include <algorithm>
#include <charconv>
#include <fmt/core.h>

namespace slc {

using nlohmann::json;

static std::string number_text(double x) { return fmt::format("{}", x); }

std::string accepted(const Rule& r) {
  bool low = r.min > -HUGE_VAL, high = r.max < kIntMax;  // an int field's own limit goes unsaid
  std::string range = low && high
                          ? fmt::format("in {}{}, {}]", r.above_min ? "(" : "[", number_text(r.min), number_text(r.max))
                      : low ? fmt::format("{} {}", r.above_min ? ">" : ">=", number_text(r.min))
                            : "";
  switch (r.kind) {
    case Rule::Integer:
      return "an integer" + (range.empty() ? "" : " " + range);
    case Rule::Number:
      return "a finite number" + (range.empty() ? "" : " " + range);
    case Rule::Text: {
      std::string list;
      for (size_t i = 0; i < r.choices.size(); ++i)
        list += (i ? (i + 1 == r.choices.size() ? " or " : ", ") : "") + r.choices[i];
      return list;
    }
    case Rule::Flag:
      return "true or false";
    case Rule::Resolution:
      return "WxH with positive integers, e.g. 640x360";
    case Rule::EffectList:
      return "a list of direct, diffuse, glossy";
  }
  return "";
}

json checked(const Parameter& p, const json& v, const std::string& where) {
  const Rule& r = p.rule;
  auto fail = [&]() -> json {
    std::string shown = v.is_string()         ? v.get<std::string>()
                        : v.is_number_float() ? fmt::format("{}", v.get<double>())  // nan, not JSON's null
                                              : v.dump();
    throw Error(fmt::format("{}: {}: must be {}", where, shown, accepted(r)));
  };
  switch (r.kind) {
    case Rule::Integer:
    case Rule::Number: {
      if (!v.is_number() || (r.kind == Rule::Integer && !v.is_number_integer())) return fail();
      double x = v.get<double>();
      if (!std::isfinite(x) || x < r.min || (r.above_min && x == r.min) || x > r.max) return fail();
      return v;
    }
    case Rule::Text:
      if (!v.is_string() || std::find(r.choices.begin(), r.choices.end(), v.get<std::string>()) == r.choices.end())
        return fail();
      return v;
    case Rule::Flag:
      return v.is_boolean() ? v : fail();
    case Rule::Resolution:
      if (!v.is_string()) return fail();
      parse_resolution(v, where);
      return v;
    case Rule::EffectList: {
      // "a,b" from the command line, ["a", "b"] from a plan: kept as "a,b", in the order of effect_names.
      std::vector<std::string> names;
      if (v.is_array()) {
        for (const json& e : v) {
          if (!e.is_string()) return fail();
          names.push_back(e);
        }
      } else if (v.is_string()) {
        names = split_commas(v);
      } else {
        return fail();
      }
      return effect_names(parse_effects(names, where));
    }
  }
  return fail();
}

json checked_text(const Parameter& p, const std::string& text, const std::string& where) {
  if (p.rule.kind == Rule::Integer) {
    long long x = 0;
    auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
    if (ec == std::errc() && end == text.data() + text.size()) return checked(p, x, where);
  } else if (p.rule.kind == Rule::Number) {
    char* end = nullptr;
    double x = std::strtod(text.c_str(), &end);
    if (!text.empty() && *end == '\0') return checked(p, x, where);
  } else {
    return checked(p, text, where);
  }
  throw Error(fmt::format("{}: {}: must be {}", where, text, accepted(p.rule)));
}

}  // namespace slc
