// Sharded plans and merged results without a device: --shard K/N parsing, the partition
// (deterministic, balanced by pixels x VPL slots x frames, an exact reference's runs in one shard
// unless they exceed half a shard's share) and
// merge's checks (same plan and build, no duplicate, missing configurations listed).
#include "error.h"
#include "merge.h"
#include "sweep.h"

#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <gtest/gtest.h>
#include <map>
#include <regex>
#include <set>
#include <unistd.h>

using namespace slc;
using nlohmann::json;
namespace fs = std::filesystem;

static std::vector<RunOptions> expand(const std::string& text) { return expand_plan(json::parse(text), "plan.json"); }

// Pixels x VPL slots of one run's frame, from the plan's resolution and RSM.
static uint64_t pairs(const RunOptions& o) {
  Effects e = resolve(o).frame.effects;
  return uint64_t(*o.width) * uint64_t(*o.height) * uint64_t(*o.rsm) * uint64_t(*o.rsm) * (e.diffuse + e.glossy);
}
// The pairs a run evaluates in its warmup, timed and stats frames, each pixel seeing one subset.
static uint64_t cost(const RunOptions& o) {
  int n = *o.interleave;
  return pairs(o) * uint64_t(o.warmup + o.frames + 1 + (o.seeds > 1 ? o.seeds : 0)) / uint64_t(n * n);
}

static const char* kManyGroups = R"({"scenes": ["cornell-box", "glossy-ring"], "backends": ["unculled", "tiled"],
  "resolutions": ["64x48", "160x90", "320x180"], "rsm": [16, 32, 48], "bounds": ["ellipsoid", "sphere"],
  "error_bounds": [1e-3, 1e-4], "interleave": [1, 4]})";

TEST(Shard, ParsesKOfNAndRefusesAnythingElse) {
  Shard s = parse_shard("2/8");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 8);
  EXPECT_EQ(parse_shard("1/1").count, 1);
  for (std::string bad : {"0/3", "4/3", "a/b", "1/0", "3", "", "/", "1/", "/3", "-1/3", "+1/3", " 1/3", "1/3x", "1.5/3",
                          "1/99999999999999999999"}) {
    try {
      parse_shard(bad);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--shard: " + bad + ":"), std::string::npos) << e.what();
    }
  }
}

TEST(Shard, SamePlanAndCountGiveTheSamePartition) {
  std::vector<RunOptions> runs = expand(kManyGroups);
  for (int n : {1, 2, 3, 5, 40}) {
    std::vector<int> a = assign_shards(runs, n), b = assign_shards(expand(kManyGroups), n);
    EXPECT_EQ(a, b) << n << " shards";
    ASSERT_EQ(a.size(), runs.size());
    for (int k : a) EXPECT_TRUE(k >= 0 && k < n) << k;
  }
}

// The runs that share an exact reference (scene, resolution, RSM, alpha: backend, bounds and error
// bound do not change it) and its cost: the runs' and the reference's, rendered once per shard that has
// any of them.
struct ReferenceGroup {
  uint64_t reference = 0, runs = 0;
  std::vector<size_t> members;
};
static std::map<std::string, ReferenceGroup> reference_groups(const std::vector<RunOptions>& runs) {
  std::map<std::string, ReferenceGroup> groups;
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunOptions& o = runs[i];
    ReferenceGroup& g =
        groups[fmt::format("{}|{}x{}|{}|{}", o.scene, *o.width, *o.height, *o.rsm, o.alpha ? *o.alpha : 0.0)];
    g.reference = pairs(o), g.runs += cost(o);
    g.members.push_back(i);
  }
  return groups;
}
// Each shard's load: its runs, plus each reference it renders once.
static std::vector<uint64_t> shard_loads(const std::vector<RunOptions>& runs, const std::vector<int>& shard, int n) {
  std::vector<uint64_t> load(size_t(n), 0);
  for (auto& [key, g] : reference_groups(runs)) {
    std::set<int> on;
    for (size_t i : g.members) load[size_t(shard[i])] += cost(runs[i]), on.insert(shard[i]);
    for (int k : on) load[size_t(k)] += g.reference;
  }
  return load;
}

TEST(Shard, AReferenceGroupStaysInOneShardUnlessItsRunsExceedHalfAShare) {
  std::vector<RunOptions> runs = expand(kManyGroups);
  std::map<std::string, ReferenceGroup> groups = reference_groups(runs);
  ASSERT_EQ(groups.size(), 18u);
  uint64_t total = 0;
  for (auto& [key, g] : groups) total += g.reference + g.runs;
  for (int n : {2, 3, 4, 6}) {
    std::vector<int> shard = assign_shards(runs, n);
    int split = 0;
    for (auto& [key, g] : groups) {
      std::set<int> on;
      for (size_t i : g.members) on.insert(shard[i]);
      if (g.runs <= total / uint64_t(n) / 2) {  // within half a shard's share: whole
        EXPECT_EQ(on.size(), 1u) << key << ", " << n << " shards";
      } else {
        split += on.size() > 1;  // chunks of one group may still meet on one shard
      }
    }
    EXPECT_EQ(std::set<int>(shard.begin(), shard.end()).size(), size_t(n)) << "18 references must reach every shard";
    if (n >= 4) {
      EXPECT_GE(split, 1) << "no group over half a share was spread, " << n << " shards";
    }
  }

  // The scene's default resolution and RSM (cornell-box: 256x256, 256) given or not: one reference.
  std::vector<RunOptions> mixed = expand(R"({"scenes": ["cornell-box"], "backends": ["tiled"]})");
  for (auto& o : expand(R"({"scenes": ["cornell-box"], "backends": ["splatting"], "resolutions": ["256x256"],
                            "rsm": [256], "alphas": [0.5]})"))
    mixed.push_back(o);
  for (auto& o : expand(R"({"scenes": ["cornell-box"], "backends": ["unculled"], "resolutions": ["256x256"]})"))
    mixed.push_back(o);
  ASSERT_EQ(mixed.size(), 3u);
  for (int n = 2; n <= 3; ++n) {
    std::vector<int> s = assign_shards(mixed, n);
    EXPECT_EQ(s[0], s[2]) << "the default and the explicit 256x256 share a reference";
    EXPECT_NE(s[0], s[1]) << "an alpha override is another reference";
  }
}

TEST(Shard, LoadsDifferByAtMostAShareAndTheCostliestRunOrReference) {
  std::vector<RunOptions> runs = expand(kManyGroups);
  uint64_t total = 0, costliest = 0;
  for (auto& [key, g] : reference_groups(runs)) {
    total += g.reference + g.runs;
    costliest = std::max(costliest, g.reference);
    for (size_t i : g.members) costliest = std::max(costliest, cost(runs[i]));
  }
  for (int n : {2, 3, 4, 6}) {
    std::vector<uint64_t> load = shard_loads(runs, assign_shards(runs, n), n);
    auto [least, most] = std::minmax_element(load.begin(), load.end());
    EXPECT_LE(*most - *least, total / uint64_t(n) + costliest) << n << " shards";
    EXPECT_LE(*most, 2 * (total / uint64_t(n)) + costliest) << n << " shards";
  }
  // Six references of equal cost (3072 pixels each) over 3 shards: two each.
  std::vector<RunOptions> equal = expand(R"({"scenes": ["glossy-ring"], "resolutions": ["64x48", "48x64", "32x96",
    "96x32", "16x192", "192x16"], "rsm": [16], "backends": ["tiled", "splatting"]})");
  std::vector<int> shard = assign_shards(equal, 3);
  std::map<int, int> runs_per_shard;
  for (int k : shard) ++runs_per_shard[k];
  EXPECT_EQ(runs_per_shard, (std::map<int, int>{{0, 4}, {1, 4}, {2, 4}}));
}

// One reference group with most of the plan's cost (as glossy-ring at 1920x1080 in the paper
// plan): kept whole it would bound the speed-up by 1 / its share; split, N shards come near N
// (within what whole runs allow: 12 runs at interleave 1 hold most of it).
TEST(Shard, ADominantReferenceGroupSpreadsOverTheShards) {
  std::vector<RunOptions> runs = expand(R"({"scenes": ["glossy-ring"], "resolutions": ["320x180"], "rsm": [64],
    "backends": ["tiled", "splatting", "clustered", "unculled"], "interleave": [1, 8],
    "error_bounds": [1e-2, 1e-3, 1e-4]})");
  for (auto& o : expand(R"({"scenes": ["cornell-box", "glossy-ring"], "resolutions": ["64x48"], "rsm": [16],
                            "interleave": [8], "backends": ["tiled"]})"))
    runs.push_back(o);
  uint64_t alone = shard_loads(runs, std::vector<int>(runs.size(), 0), 1)[0];
  uint64_t dominant = 0;
  for (auto& [key, g] : reference_groups(runs)) dominant = std::max(dominant, g.reference + g.runs);
  EXPECT_GT(double(dominant), 0.9 * double(alone)) << "the plan must have one dominant group";
  for (int n : {2, 4, 8}) {
    std::vector<uint64_t> load = shard_loads(runs, assign_shards(runs, n), n);
    double speedup = double(alone) / double(*std::max_element(load.begin(), load.end()));
    EXPECT_GT(speedup, 0.7 * n) << n << " shards";
    std::printf("  %d shards: estimated speed-up %.2f (kept whole at most %.2f)\n", n, speedup,
                double(alone) / double(dominant));
  }
}

// The shipped plans that need more than one machine, by the same cost estimate: each shard's runs
// plus each reference it renders (paper: one glossy-ring group held 71 % of it, so N shards were
// 1.4x at best while groups stayed whole).
// The figures are those docs/sharding.md states ("the estimate gives `paper` A / B / C on 2 / 4 / 8
// shards and `default` ..."), read from it: the estimate is deterministic, so it must equal them
// to the page's rounding (0.005); a change of the plans or of assign_shards shows here until
// the page says what it gives.
TEST(Shard, ShippedPlansScaleWithShards) {
  std::ifstream in(SLC_SOURCE_DIR "/docs/sharding.md");
  std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::smatch m;
  const std::regex claim(
      R"(`paper` ([0-9.]+)x / ([0-9.]+)x / ([0-9.]+)x on 2 / 4 / 8 shards\s+and `default` ([0-9.]+)x / ([0-9.]+)x / ([0-9.]+)x)");
  ASSERT_TRUE(std::regex_search(readme, m, claim)) << "docs/sharding.md no longer states the shipped plans' speed-ups";
  for (int plan = 0; plan < 2; ++plan) {
    const char* name = plan == 0 ? "paper" : "default";
    std::vector<RunOptions> runs = expand_plan(fmt::format("{}/scripts/plans/{}.json", SLC_SOURCE_DIR, name));
    uint64_t alone = shard_loads(runs, std::vector<int>(runs.size(), 0), 1)[0];
    for (int k = 0; k < 3; ++k) {
      int n = 2 << k;
      double claimed = std::stod(m[1 + 3 * plan + k].str());
      std::vector<uint64_t> load = shard_loads(runs, assign_shards(runs, n), n);
      double speedup = double(alone) / double(*std::max_element(load.begin(), load.end()));
      EXPECT_NEAR(speedup, claimed, 0.005) << name << ", " << n << " shards: docs/sharding.md says " << claimed << "x";
      std::printf("  %-8s %d shards: estimated speed-up %.3f (docs/sharding.md: %.2f)\n", name, n, speedup, claimed);
    }
  }
}

// With repeats > 1 the methods of one comparison are timed together, round by round, so that their
// ratios compare methods on one machine: no split divides them, in the shipped plans that time
// repeats (default, paper), on 2 to 8 shards.
TEST(Shard, TheMethodsOfOneComparisonShareAShard) {
  for (const char* name : {"default", "paper"}) {
    std::vector<RunOptions> runs = expand_plan(fmt::format("{}/scripts/plans/{}.json", SLC_SOURCE_DIR, name));
    for (int n : {2, 4, 8}) {
      std::vector<int> shard = assign_shards(runs, n);
      std::map<std::string, std::set<int>> shards_of;
      for (size_t i = 0; i < runs.size(); ++i)
        if (runs[i].repeats > 1) shards_of[comparison_key(runs[i])].insert(shard[i]);
      EXPECT_FALSE(shards_of.empty()) << name;
      for (auto& [key, shards] : shards_of) EXPECT_EQ(shards.size(), 1u) << name << ", " << n << " shards: " << key;
    }
  }
}

// Shard files as a sweep writes them (records reduced to what merge reads), one per shard.
struct Shards {
  fs::path dir;
  json plan = json::parse(kManyGroups);
  std::vector<RunOptions> runs = expand_plan(plan, "many.json");
  std::vector<std::string> paths;

  explicit Shards(int count) : dir(fs::temp_directory_path() / fmt::format("slc_shards_{}", getpid())) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::vector<int> shard = assign_shards(runs, count);
    for (int k = 0; k < count; ++k) {
      json r = {{"schema_version", 1},
                {"tool", {{"name", "slcbench"}, {"git_commit", "abc"}, {"build_type", "Release"}}},
                {"created", "2026-01-01T00:00:00Z"},
                {"device", {{"name", fmt::format("gpu {}", k)}}},
                {"plan", {{"path", "many.json"}, {"definition", plan}, {"hash", plan_hash(plan)}}},
                {"shard", {{"index", k + 1}, {"count", count}}},
                {"runs", json::array()}};
      for (size_t i = 0; i < runs.size(); ++i)
        if (shard[i] == k)
          r["runs"].push_back({{"scene", runs[i].scene},
                               {"backend", runs[i].backends[0]},
                               {"status", "ok"},
                               {"config_id", config_id(runs[i])}});
      write(k, r);
    }
  }
  ~Shards() { fs::remove_all(dir); }
  json read(int k) const {
    std::ifstream file(paths[size_t(k)]);
    return json::parse(file);
  }
  void write(int k, const json& r) {
    if (paths.size() <= size_t(k)) paths.resize(size_t(k) + 1);
    paths[size_t(k)] = (dir / fmt::format("shard{}.json", k + 1)).string();
    std::ofstream(paths[size_t(k)]) << r.dump(2);
  }
  std::string out() const { return (dir / "merged.json").string(); }
};

static void expect_refused(const MergeOptions& m, const std::string& needle) {
  try {
    merge(m);
    ADD_FAILURE() << "merged, expected: " << needle;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(m.out)) << "a refused merge left " << m.out;
}

TEST(Merge, ShardsInAnyOrderGiveThePlanOrderWithEachRunsDevice) {
  Shards s(3);
  EXPECT_EQ(merge({s.out(), "", {s.paths[2], s.paths[0], s.paths[1]}}), 0u);
  std::ifstream file(s.out());
  json m = json::parse(file);
  ASSERT_EQ(m["runs"].size(), s.runs.size());
  std::vector<int> shard = assign_shards(s.runs, 3);
  for (size_t i = 0; i < s.runs.size(); ++i) {
    EXPECT_EQ(m["runs"][i]["config_id"], config_id(s.runs[i]));
    EXPECT_EQ(m["runs"][i]["device"]["name"], fmt::format("gpu {}", shard[i]));
  }
  EXPECT_EQ(m["plan"]["hash"], plan_hash(s.plan));
  EXPECT_EQ(m["missing"], json::array());
  EXPECT_EQ(m["merged"].size(), 3u);
  EXPECT_FALSE(m.contains("shard")) << "a merged file is no shard";
}

TEST(Merge, ADuplicateConfigurationIsRefused) {
  Shards s(3);
  json second = s.read(1);
  json first = s.read(0);
  second["runs"].push_back(first["runs"][0]);
  s.write(1, second);
  expect_refused({s.out(), "", s.paths}, "a duplicate (also in " + s.paths[0] + ")");
  expect_refused({s.out(), "", {s.paths[0], s.paths[0]}}, "the same shard as");
}

TEST(Merge, AnotherPlanOrBuildIsRefused) {
  Shards s(2);
  json other = s.read(1);
  other["plan"]["definition"]["frames"] = 9;
  other["plan"]["hash"] = plan_hash(other["plan"]["definition"]);
  s.write(1, other);
  expect_refused({s.out(), "", s.paths}, "another plan than " + s.paths[0]);
  other["plan"] = s.read(0)["plan"];
  other["tool"]["git_commit"] = "def";
  s.write(1, other);
  expect_refused({s.out(), "", s.paths}, "another build than " + s.paths[0]);
  other = s.read(0);
  other["shard"]["count"] = 3;
  s.write(1, other);
  expect_refused({s.out(), "", s.paths}, "shard.count: 3");
  other = s.read(0);
  other["plan"]["definition"]["frames"] = 9;  // edited without its hash
  s.write(1, other);
  expect_refused({s.out(), "", s.paths}, "does not match plan.definition");
  other.erase("shard");
  s.write(1, other);
  expect_refused({s.out(), "", s.paths}, "shard.index: missing");
}

TEST(Merge, MissingConfigurationsAreListed) {
  Shards s(3);
  json first = s.read(0);
  json dropped = first["runs"][1];
  first["runs"].erase(1);
  s.write(0, first);
  std::set<std::string> expected{dropped["config_id"].get<std::string>()};
  json third = s.read(2);
  for (auto& r : third["runs"]) expected.insert(r["config_id"].get<std::string>());
  EXPECT_EQ(merge({s.out(), "", {s.paths[0], s.paths[1]}}), expected.size());
  std::ifstream file(s.out());
  json m = json::parse(file);
  EXPECT_EQ(m["missing"].get<std::set<std::string>>(), expected);
  EXPECT_EQ(m["runs"].size() + expected.size(), s.runs.size());
}
