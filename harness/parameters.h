// Every parameter of a run in one table: the record's key, the command-line flag, the plan field,
// the default, the one check of its values and the help. The CLI (main.cpp), the sweep plan
// (sweep.cpp), the record (record.cpp) and the schema check (`slcbench parameters`,
// tests/check_parameters.py) all read it. The front end's rows are in parameters.cpp; a backend's
// own rows are beside its code and registered with it (backends/registry.cpp).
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

// The front end's rows, then every backend's.
const std::vector<Parameter>& parameters();
const std::vector<Parameter>& frontend_parameters();

// VALUE checked against P's rule, as the run uses it (an effect list becomes "a,b"); WHERE
// names the flag or plan field in the message, which also gives the value and what is accepted.
nlohmann::json checked(const Parameter& p, const nlohmann::json& value, const std::string& where);
// TEXT from the command line as the JSON value a plan would give, checked.
nlohmann::json checked_text(const Parameter& p, const std::string& text, const std::string& where);
// Stores a checked VALUE of P in O.
void apply(RunOptions& o, const Parameter& p, const nlohmann::json& value);
// P's value in O (null: not given), as recorded.
nlohmann::json value_of(const RunOptions& o, const Parameter& p);

// The table itself, for `slcbench parameters` and the schema check.
nlohmann::json parameters_json();

}  // namespace slc
