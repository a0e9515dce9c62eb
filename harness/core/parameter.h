// One row of the parameter table (bench/parameters.h): the record's key, the command-line flag,
// the plan field, the default, the one check of its values and the help. Here, below every layer,
// because a backend declares its own rows beside its code (backends/registry.cpp) and checks them.
#pragma once
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace slc {

struct RunOptions;
struct FrameLayout;

// The values a parameter takes.
struct Rule {
  enum Kind { Integer, Number, Text, Flag, Resolution, EffectList } kind;
  double min = -HUGE_VAL, max = HUGE_VAL;  // Integer, Number; Resolution: of each side
  bool above_min = false;                  // min itself is not accepted
  std::vector<std::string> choices;        // Text: the accepted values
};

struct Parameter {
  const char* key;   // under the record's "parameters" (resolution: "width" and "height")
  const char* flag;  // command line; a Flag given there sets the opposite of its default
  const char* plan;  // the plan's field
  const char* axis;  // an axis (the plan field is an array, one run per value): its tag in config_id;
                     // null: one value for the whole plan (or part)
  Rule rule;
  nlohmann::json fallback;  // the default; null: the scene's, or as the help says
  const char* help;
  // The front end's parameters live in RunOptions fields. A backend's own have neither: they
  // live in RunOptions::backend[key], and RESOLVE may turn a default into the value used.
  void (*set)(RunOptions&, const nlohmann::json&) = nullptr;
  nlohmann::json (*get)(const RunOptions&) = nullptr;  // null where not given
  nlohmann::json (*resolve)(const nlohmann::json& value, const FrameLayout&) = nullptr;
};

// VALUE checked against P's rule, as the run uses it (an effect list becomes "a,b"); WHERE
// names the flag or plan field in the message, which also gives the value and what is accepted.
nlohmann::json checked(const Parameter& p, const nlohmann::json& value, const std::string& where);
// TEXT from the command line as the JSON value a plan would give, checked.
nlohmann::json checked_text(const Parameter& p, const std::string& text, const std::string& where);
// What RULE accepts, for messages and the help ("an integer >= 1").
std::string accepted(const Rule& r);
// The largest value of an int field: a rule's max at or above it goes unsaid.
constexpr double kIntMax = 2147483647;

}  // namespace slc
