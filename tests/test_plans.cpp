// Plans: parts share the top level's fields and name themselves in errors; every shipped plan
// expands; ./scripts/bench's default plan fits its 5 minutes on a 2-core lavapipe machine by the
// cost model of scripts/plans/README.md ("Cost model"), counted from its expanded runs.
#include "error.h"
#include "options.h"
#include "run.h"
#include "scene.h"
#include "sweep.h"

#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <gtest/gtest.h>
#include <map>
#include <set>
#include <unistd.h>

using namespace slc;
namespace fs = std::filesystem;

static std::string write_plan(const std::string& name, const std::string& text) {
  fs::path p = fs::temp_directory_path() / fmt::format("slc_plan_{}_{}.json", name, getpid());
  std::ofstream(p) << text;
  return p.string();
}

TEST(Plans, PartsShareTheTopLevelAndOldPlansStayValid) {
  std::string plan = write_plan("parts", R"({"scenes": ["cornell-box"], "rsm": [16], "frames": 2,
    "parts": [{"backends": ["tiled", "unculled"]}, {"backends": ["tiled"], "rsm": [8, 32], "frames": 1}]})");
  std::vector<RunOptions> runs = expand_plan(plan);
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(runs[0].backends[0], "tiled");
  EXPECT_EQ(*runs[1].rsm, 16);
  EXPECT_EQ(runs[1].frames, 2);
  EXPECT_EQ(*runs[2].rsm, 8);
  EXPECT_EQ(*runs[3].rsm, 32);
  EXPECT_EQ(runs[3].frames, 1);
  std::string old = write_plan("old", R"({"scenes": ["cornell-box"], "backends": ["tiled"], "rsm": [8, 16]})");
  EXPECT_EQ(expand_plan(old).size(), 2u);
  fs::remove(plan), fs::remove(old);
}

TEST(Plans, ABadPartNamesItselfAndTheField) {
  auto expect_error = [](const std::string& text, const std::vector<std::string>& needles) {
    std::string plan = write_plan("badpart", text);
    try {
      expand_plan(plan);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      for (auto& n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << e.what();
    }
    fs::remove(plan);
  };
  expect_error(R"({"scenes": ["cornell-box"], "parts": [{}, {"rsm": [-1]}]})", {"parts[1]", "rsm: -1"});
  expect_error(R"({"scenes": ["cornell-box"], "parts": [{"colour": 1}]})", {"parts[0]", "colour"});
  expect_error(R"({"scenes": ["cornell-box"], "parts": []})", {"parts", "non-empty"});
  expect_error(R"({"parts": [{"backends": ["tiled"]}]})", {"parts[0]", "scenes"});
  // The same configuration twice: --resume could not tell the two apart.
  expect_error(R"({"scenes": ["cornell-box"], "backends": ["tiled"], "parts": [{}, {"bias_seeds": 4}]})",
               {"parts[1]", "cornell-box|tiled", "earlier part"});
}

TEST(Plans, EveryShippedPlanExpands) {
  int plans = 0;
  for (auto& entry : fs::directory_iterator(fs::path(SLC_SOURCE_DIR) / "scripts" / "plans")) {
    if (entry.path().extension() != ".json") continue;
    ++plans;
    std::vector<RunOptions> runs;
    EXPECT_NO_THROW(runs = expand_plan(entry.path().string())) << entry.path();
    EXPECT_FALSE(runs.empty()) << entry.path();
  }
  EXPECT_GE(plans, 4);
}

// scripts/plans/README.md, "Cost model": seconds on a 2-core lavapipe machine (measured with
// other builds running beside it, so an idle machine is faster).
struct CostModel {
  double run = 0.3;           // per run: front end, pipelines, backend, read-backs, results
  double frame = 0.03;        // per render: G-buffer, RSM, VPLs, bounds, resolve at these sizes
  double pixel_vpl = 2.5e-8;  // per pixel and VPL slot the backend evaluates
  std::map<std::string, double> evaluated{
      {"reference", 1}, {"unculled", 1}, {"tiled", 0.3}, {"splatting", 0.3}, {"clustered", 1}};
  // Per VPL slot (proxies); clustered's compute assignment rasterizes none.
  std::map<std::string, double> vpl{{"splatting", 3e-5}, {"clustered", 1e-4}};
  double reference_renders = 1;  // the frame alone: a reference has no stats frame
  double analyze_and_report = 30;
};

struct Cost {
  double seconds = 0;
  size_t runs = 0, references = 0;
};

static Cost plan_cost(const std::string& path, const CostModel& m = {}) {
  Cost c;
  std::set<std::string> references;
  SceneFiles scenes;
  for (const RunOptions& o : expand_plan(path)) {
    RunConfig config = resolve(o, &scenes);
    const FrameSettings& s = config.frame.settings;
    const Effects& e = config.frame.effects;
    double pixels = double(s.width) * s.height;
    double vpls = double(s.rsm) * s.rsm * (int(e.diffuse) + int(e.glossy));  // slots: at most this many
    double n2 = double(s.interleave) * s.interleave;
    const std::string& b = o.backends.at(0);
    double renders =
        (o.warmup + o.frames) * o.repeats + 1 + (o.per_frame_stats ? o.frames : 0) + (o.seeds > 1 ? o.seeds : 0);
    bool proxies = !(b == "clustered" && o.backend.value("cluster_assign", "raster") == "compute");
    double vpl_cost = m.vpl.count(b) && proxies ? m.vpl.at(b) : 0;
    c.seconds += m.run + renders * (m.frame + pixels * vpls / n2 * m.evaluated.at(b) * m.pixel_vpl + vpls * vpl_cost);
    ++c.runs;
    if (!o.errors) continue;
    for (const ReferenceId& id : config.references)  // the exact one, then the interleaved one
      if (references.insert(id.text()).second)
        c.seconds +=
            m.reference_renders * pixels * vpls / double(id.settings.interleave * id.settings.interleave) * m.pixel_vpl;
  }
  c.references = references.size();
  return c;
}

TEST(Plans, TheCostModelCountsEachReferenceOnce) {
  // Two backends of one configuration share their references: exact and interleaved.
  std::string plan = write_plan("cost", R"({"scenes": ["cornell-box"], "backends": ["tiled", "unculled"],
    "resolutions": ["100x100"], "rsm": [10], "interleave": [2], "frames": 1, "warmup": 0})");
  CostModel m;
  Cost c = plan_cost(plan, m);
  EXPECT_EQ(c.runs, 2u);
  EXPECT_EQ(c.references, 2u);
  double pv = 1e4 * 100 * m.pixel_vpl;  // cornell-box: diffuse VPLs only
  double renders = 2;                   // the timed frame and the stats frame
  double tiled = m.run + renders * (m.frame + pv / 4 * m.evaluated["tiled"]);
  double unculled = m.run + renders * (m.frame + pv / 4);
  double expected = tiled + unculled + m.reference_renders * (pv + pv / 4);
  EXPECT_NEAR(c.seconds, expected, 1e-9);
  fs::remove(plan);
}

TEST(Plans, TheDefaultBenchFitsFiveMinutesOnLavapipe) {
  CostModel m;
  Cost c = plan_cost(std::string(SLC_SOURCE_DIR) + "/scripts/plans/default.json", m);
  fmt::print("default plan: {} runs, {} references, {:.0f} s by the cost model + {:.0f} s analysis and report\n",
             c.runs, c.references, c.seconds, m.analyze_and_report);
  EXPECT_LE(c.seconds + m.analyze_and_report, 300.0)
      << c.runs << " runs and " << c.references << " references: " << c.seconds << " s by the cost model";
  EXPECT_GT(c.runs, 50u) << "the default plan no longer sweeps what the findings need";
}

// A command reads each scene file once (SceneFiles): the second get of a file that is gone since
// is the scene read the first time, not a read error.
TEST(Plans, SceneFilesReadEachFileOnce) {
  std::filesystem::path copy = testing::TempDir() + "scene-files-once.json";
  std::filesystem::copy_file(SLC_SOURCE_DIR "/tests/data/scenes/valid.json", copy,
                             std::filesystem::copy_options::overwrite_existing);
  SceneFiles files;
  const Scene& first = files.get(copy.string(), "");
  std::filesystem::remove(copy);
  EXPECT_THROW(load_scene(copy.string()), Error) << "the file is gone";
  const Scene* again = nullptr;
  EXPECT_NO_THROW(again = &files.get(copy.string(), ""));
  EXPECT_EQ(again, &first);
  EXPECT_EQ(files.loaded.size(), 1u);
}
