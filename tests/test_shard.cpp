// Sharded plans and merged results without a device: --shard K/N parsing, the partition
// (deterministic, balanced by pixels x VPL slots x frames, one shard per exact reference) and
// merge's checks (same plan and build, no duplicate, missing configurations listed).
#include "error.h"
#include "merge.h"
#include "sweep.h"

#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <gtest/gtest.h>
#include <map>
#include <set>
#include <unistd.h>

using namespace slc;
using nlohmann::json;
namespace fs = std::filesystem;

static std::vector<RunOptions> expand(const std::string& text) { return expand_plan(json::parse(text), "plan.json"); }

// Pixels x VPL slots of one run's frame, from the plan's resolution and RSM.
static uint64_t pairs(const RunOptions& o) {
  Effects e = effects_for(load_scene(o.scene), o);
  return uint64_t(*o.width) * uint64_t(*o.height) * uint64_t(*o.rsm) * uint64_t(*o.rsm) * (e.diffuse + e.glossy);
}
// The pairs a run evaluates in its warmup, timed and stats frames, each pixel seeing one subset.
static uint64_t cost(const RunOptions& o) {
  int n = *o.interleave;
  return pairs(o) * uint64_t(o.warmup + o.frames + 1) / uint64_t(n * n);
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

TEST(Shard, RunsThatShareAnExactReferenceShareAShard) {
  // Backend, bounds and error bound do not change the exact reference; scene, resolution and RSM do.
  std::vector<RunOptions> runs = expand(kManyGroups);
  std::vector<int> shard = assign_shards(runs, 4);
  std::map<std::string, std::set<int>> shards_of_reference;
  for (size_t i = 0; i < runs.size(); ++i)
    shards_of_reference[fmt::format("{}|{}x{}|{}", runs[i].scene, *runs[i].width, *runs[i].height, *runs[i].rsm)]
        .insert(shard[i]);
  EXPECT_EQ(shards_of_reference.size(), 18u);
  for (auto& [reference, shards] : shards_of_reference) EXPECT_EQ(shards.size(), 1u) << reference;
  EXPECT_EQ(std::set<int>(shard.begin(), shard.end()).size(), 4u) << "18 references must reach every shard";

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

TEST(Shard, LoadsDifferByAtMostTheCostliestReferenceGroup) {
  std::vector<RunOptions> runs = expand(kManyGroups);
  std::map<std::string, uint64_t> group_cost;  // its runs' and its exact reference's
  std::map<std::string, size_t> first_run;
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunOptions& o = runs[i];
    std::string key = fmt::format("{}|{}x{}|{}", o.scene, *o.width, *o.height, *o.rsm);
    if (first_run.emplace(key, i).second) group_cost[key] += pairs(o);
    group_cost[key] += cost(o);
  }
  uint64_t costliest = 0, total = 0;
  for (auto& [key, c] : group_cost) costliest = std::max(costliest, c), total += c;
  for (int n : {2, 3, 4, 6}) {
    std::vector<uint64_t> load(size_t(n), 0);
    std::vector<int> shard = assign_shards(runs, n);
    for (auto& [key, c] : group_cost) load[size_t(shard[first_run[key]])] += c;
    auto [least, most] = std::minmax_element(load.begin(), load.end());
    EXPECT_LE(*most - *least, costliest) << n << " shards";
    EXPECT_LE(*most, total / uint64_t(n) + costliest) << n << " shards";
  }
  // Six references of equal cost (3072 pixels each) over 3 shards: two each.
  std::vector<RunOptions> equal = expand(R"({"scenes": ["glossy-ring"], "resolutions": ["64x48", "48x64", "32x96",
    "96x32", "16x192", "192x16"], "rsm": [16], "backends": ["tiled", "splatting"]})");
  std::vector<int> shard = assign_shards(equal, 3);
  std::map<int, int> runs_per_shard;
  for (int k : shard) ++runs_per_shard[k];
  EXPECT_EQ(runs_per_shard, (std::map<int, int>{{0, 4}, {1, 4}, {2, 4}}));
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
