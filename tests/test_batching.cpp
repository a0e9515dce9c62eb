// Bounded submits: the exact reference and the unculled sum split into bands of rows equal one
// dispatch bit for bit; a device lost in a sweep fails that run only, and --resume redoes it.
#include "gpu.h"

#include <cstdlib>
#include <sys/wait.h>
#include <filesystem>
#include <fmt/core.h>
#include <fstream>

using namespace slc;
using namespace slc::test;
namespace fs = std::filesystem;

// Renders with stats; BOUND_MS: SLC_SUBMIT_BOUND_MS. SUBMITS: how many it made.
static Rendered render_bounded(const Scene& scene, const FrameSettings& s, const std::string& backend,
                               const char* bound_ms, uint64_t& submits) {
  setenv("SLC_SUBMIT_BOUND_MS", bound_ms, 1);
  uint64_t before = device().submits;
  Rendered r = render(device(), scene, frame_config(s, scene_effects(scene)), backend);
  submits = device().submits - before;
  unsetenv("SLC_SUBMIT_BOUND_MS");
  return r;
}

TEST(Batching, BandedPassesEqualOneDispatchBitForBit) {
  Scene scene = load_scene("glossy-ring");
  for (std::string backend : {"reference", "unculled"})
    for (int n : {1, 2}) {
      FrameSettings s = small_frame(scene, 48, 32, 16, n);
      uint64_t whole_submits = 0, banded_submits = 0;
      Rendered whole = render_bounded(scene, s, backend, "1e9", whole_submits);  // one dispatch: 1e15 pairs fit
      // A bound of 0.1 us: a band of one shading row each.
      Rendered banded = render_bounded(scene, s, backend, "0.0001", banded_submits);
      std::string what = fmt::format("{} at interleave {}", backend, n);
      EXPECT_GE(banded_submits, whole_submits + 2 * (32 - 1)) << what << ": not banded (a frame and a stats frame)";
      EXPECT_TRUE(banded.indirect == whole.indirect) << what;
      EXPECT_TRUE(banded.final_image == whole.final_image) << what;
      EXPECT_TRUE(banded.counts.all == whole.counts.all) << what;
      EXPECT_EQ(banded.stats.all.vpls_per_pixel, whole.stats.all.vpls_per_pixel) << what;
    }
}

static nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// The fault injected through SLC_INJECT_DEVICE_LOST (in the runs whose config_id holds it, every
// submit fails as on a lost device, until the device is created again): that run fails with the reason, the sweep makes
// the device again and finishes with exit status 3 (partial results); --resume renders only the failed run.
TEST(Batching, ALostDeviceFailsOneRunAndResumeRedoesOnlyIt) {
  fs::path dir = fs::temp_directory_path() / fmt::format("slc_device_lost_{}", getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string plan = (dir / "plan.json").string(), out = (dir / "r.json").string();
  std::ofstream(plan) << R"({"scenes": ["cornell-box"], "backends": ["unculled"], "resolutions": ["24x16"],
    "rsm": [8], "interleave": [2], "bounds": ["ellipsoid", "sphere"], "seeds": [1, 2], "frames": 1, "warmup": 0})";
  std::string sweep = fmt::format("\"{}\" sweep {} --out {}", SLC_BIN, plan, out);
  std::string cmd = fmt::format("SLC_INJECT_DEVICE_LOST='sphere|seed1' {} 2> {}/lost.log", sweep, dir.string());
  int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3) << cmd;
  nlohmann::json lost = read_json(out);
  ASSERT_EQ(lost["runs"].size(), 4u);
  std::string failed_id;
  for (auto& r : lost["runs"]) {
    bool injected = r["config_id"].get<std::string>().find("sphere|seed1") != std::string::npos;
    EXPECT_EQ(r["status"], injected ? "failed" : "ok") << r["config_id"];
    if (!injected) continue;
    failed_id = r["config_id"];
    EXPECT_NE(r["error_message"].get<std::string>().find("the device was lost"), std::string::npos) << r.dump(2);
  }
  ASSERT_FALSE(failed_id.empty());

  cmd = fmt::format("{} --resume 2> {}/resume.log", sweep, dir.string());
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream log_file(dir / "resume.log");
  std::string log(std::istreambuf_iterator<char>(log_file), {});
  EXPECT_NE(log.find("[1/1] " + failed_id), std::string::npos) << "resume did not render only the failed run:\n" << log;
  nlohmann::json resumed = read_json(out);
  ASSERT_EQ(resumed["runs"].size(), 4u);
  for (auto& r : resumed["runs"]) {
    EXPECT_EQ(r["status"], "ok") << r["config_id"];
    if (r["config_id"] == failed_id) continue;
    for (auto& before : lost["runs"]) {
      if (before["config_id"] == r["config_id"]) {
        EXPECT_EQ(before, r) << "a run that did not fail was changed";
      }
    }
  }
  fs::remove_all(dir);
}
