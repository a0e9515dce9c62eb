// The parameter table (parameters.h) is the one place a parameter is declared: its keys are
// unique, RunOptions' defaults are the table's, every parameter reaches a run from the command
// line and from a plan with the same value, and a bad value is refused naming the field, the value
// and what is accepted. The schema side is tests/check_parameters.py.
#include "error.h"
#include "options.h"
#include "parameters.h"
#include "record.h"
#include "sweep.h"

#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <gtest/gtest.h>
#include <set>
#include <unistd.h>

using namespace slc;
using nlohmann::json;

// A value each parameter accepts that is not its default, as a plan gives it.
static json other_value(const Parameter& p) {
  const Rule& r = p.rule;
  switch (r.kind) {
    case Rule::Integer:
      return json(int64_t(std::max(r.min, 0.0)) + 3);
    case Rule::Number:
      return r.max <= 1 ? json(0.25) : json(std::max(r.min, 0.0) + 1.5);
    case Rule::Text:
      return json(r.choices.back() == p.fallback ? r.choices.front() : r.choices.back());
    case Rule::Flag:
      return json(!p.fallback.get<bool>());
    case Rule::Resolution:
      return json("33x17");
    case Rule::EffectList:
      return json::array({"glossy", "direct"});
  }
  return json();
}

TEST(Parameters, KeysFlagsAndPlanFieldsAreUnique) {
  std::set<std::string> keys, flags, fields{"scenes", "backends", "description", "parts"};
  for (const Parameter& p : parameters()) {
    EXPECT_TRUE(keys.insert(p.key).second) << p.key;
    EXPECT_TRUE(flags.insert(p.flag).second) << p.flag;
    EXPECT_TRUE(fields.insert(p.plan).second) << p.plan;
    EXPECT_EQ(std::string(p.flag).rfind("--", 0), 0u) << p.flag;
    EXPECT_FALSE(std::string(p.help).empty()) << p.key;
    EXPECT_EQ(p.set == nullptr, p.get == nullptr) << p.key << ": a front-end row has both, a backend's neither";
  }
  EXPECT_GE(parameters().size(), frontend_parameters().size() + 4) << "the backends' rows are in the table";
}

TEST(Parameters, RunOptionsDefaultsAreTheTablesDefaults) {
  RunOptions o;
  for (const Parameter& p : frontend_parameters()) EXPECT_EQ(value_of(o, p), p.fallback) << p.key;
  for (const Parameter& p : parameters())
    if (p.fallback.is_null())
      continue;
    else
      EXPECT_NO_THROW(checked(p, p.fallback, p.key)) << p.key << ": the default must pass its own check";
}

TEST(Parameters, EveryParameterReachesARunFromTheCommandLineAndThePlan) {
  std::filesystem::path plan = std::filesystem::temp_directory_path() / fmt::format("slc_param_{}.json", getpid());
  for (const Parameter& p : parameters()) {
    json v = other_value(p);
    json definition = {{"scenes", {"cornell-box"}}, {"backends", {"tiled"}}, {p.plan, p.axis ? json::array({v}) : v}};
    std::ofstream(plan) << definition.dump();
    std::vector<RunOptions> runs = expand_plan(plan.string());
    ASSERT_EQ(runs.size(), 1u) << p.key;
    json expected = checked(p, v, p.key);
    RunOptions from_cli;
    std::string text = v.is_string() ? v.get<std::string>() : v.is_array() ? "glossy,direct" : v.dump();
    apply(from_cli, p, p.rule.kind == Rule::Flag ? v : checked_text(p, text, p.flag));
    EXPECT_EQ(value_of(runs[0], p), value_of(from_cli, p)) << p.key;
    EXPECT_NE(value_of(runs[0], p), value_of(RunOptions{}, p)) << p.key << ": the plan's value did not reach the run";
    if (p.rule.kind == Rule::EffectList) {
      EXPECT_EQ(expected, "direct,glossy") << "in the order of effect_names";
    }
  }
  std::filesystem::remove(plan);
}

TEST(Parameters, ABadValueNamesTheFieldTheValueAndWhatIsAccepted) {
  for (const Parameter& p : parameters()) {
    const Rule& r = p.rule;
    json bad = r.kind == Rule::Integer      ? json(int64_t(r.min) - 1)
               : r.kind == Rule::Number     ? json(r.max < HUGE_VAL    ? r.max + 1
                                                   : r.min > -HUGE_VAL ? r.min - 1
                                                                       : NAN)
               : r.kind == Rule::Text       ? json("nope")
               : r.kind == Rule::Flag       ? json(1)
               : r.kind == Rule::Resolution ? json("0x16")
                                            : json("sparkle");
    std::string shown = bad.is_string() ? bad.get<std::string>() : fmt::format("{}", bad.get<double>());
    if (bad.is_number_integer()) shown = bad.dump();
    try {
      checked(p, bad, std::string("plan.json: ") + p.plan);
      ADD_FAILURE() << p.key << ": " << shown << " was accepted";
    } catch (const Error& e) {
      std::string m = e.what();
      EXPECT_NE(m.find(std::string("plan.json: ") + p.plan + ": " + shown), std::string::npos) << m;
    }
  }
  EXPECT_THROW(checked_text(parameters()[1], "12abc", "--rsm"), Error) << "trailing text after a number";
}

// Adding a parameter is its row (and, for the front end's, its RunOptions field) plus its schema
// property: nothing else names it. For every row, a value other than its default reaches the run
// as resolved once (RunConfig), the record's parameters and, for an axis, the config_id; a
// backend's own reaches the options every backend is made with. (The schema: check_parameters.py.)
TEST(Parameters, EveryRowReachesTheResolvedRunItsRecordAndItsId) {
  RunOptions base;
  base.backends = {"tiled"};
  SceneFiles scenes;
  json plain = recorded_parameters(resolve(base, &scenes).used);
  for (const Parameter& p : parameters()) {
    RunOptions o = base;
    apply(o, p, checked(p, other_value(p), p.key));
    RunConfig c = resolve(o, &scenes);
    json used = value_of(c.used, p), recorded = recorded_parameters(c.used);
    EXPECT_EQ(used, value_of(o, p)) << p.key << ": resolving changed a value given";
    json entries = used.is_object() ? used : json{{p.key, used}};  // the resolution: width and height
    for (auto& [key, value] : entries.items()) {
      EXPECT_EQ(recorded.value(key, json()), value) << p.key << ": not recorded as used";
      EXPECT_NE(recorded.value(key, json()), plain.value(key, json())) << p.key << ": the record did not change";
    }
    EXPECT_EQ(recorded.size(), plain.size()) << p.key << ": a record has every row, given or not";
    if (p.axis) {
      EXPECT_NE(config_id(o), config_id(base)) << p.key << ": an axis must tell runs apart";
    }
    if (!p.set) {
      EXPECT_EQ(c.frame.backend.value(p.key, json()), used) << p.key << ": not what the backends get";
    }
  }
}

// --resume and merge match runs by config_id, so results written before the table keep theirs.
TEST(Parameters, ConfigIdsKeepTheirFormat) {
  RunOptions o;
  o.scene = "glossy-ring", o.backends = {"tiled"};
  o.width = 640, o.height = 360, o.rsm = 128, o.alpha = 0.1f, o.error_bound = 5e-4f, o.seed = 3;
  EXPECT_EQ(config_id(o), "glossy-ring|tiled|640x360|rsm128|ndefault|alpha0.1|delta0.0005|stochastic|ellipsoid|seed3");
  EXPECT_EQ(config_id(RunOptions{}),
            "cornell-box|reference|defaultxdefault|rsmdefault|ndefault|alphadefault|deltadefault|stochastic|"
            "ellipsoid|seed1");
}
