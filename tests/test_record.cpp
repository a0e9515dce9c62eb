// The real tool's record against what it claims to be: the final image is direct plus indirect,
// its errors are those of its images against references rendered here, its VPL statistics are
// the averages of its count images, and --seeds K gives the error of the K-seed mean.
#include "gpu.h"
#include "images.h"

#include <filesystem>
#include <fmt/core.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unistd.h>

using namespace slc;
using namespace slc::test;
namespace fs = std::filesystem;
using nlohmann::json;

// Runs `slcbench run ARGS` into a fresh folder; returns the folder (the record is r.json, the
// images are under img/).
static fs::path run_tool(const std::string& args, const std::string& tag) {
  fs::path dir = fs::temp_directory_path() / fmt::format("slc_record_{}_{}", tag, getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string cmd = fmt::format("\"{}\" run {} --out {} --images {} > {} 2>&1", SLC_BIN, args,
                                (dir / "r.json").string(), (dir / "img").string(), (dir / "log.txt").string());
  int status = std::system(cmd.c_str());
  EXPECT_EQ(status, 0) << cmd;
  return dir;
}

static json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

static std::vector<float> read_image(const fs::path& p, int width, int height) {
  int w = 0, h = 0;
  std::vector<float> rgba = read_exr(p.string(), w, h);
  EXPECT_EQ(w, width) << p;
  EXPECT_EQ(h, height) << p;
  return rgba;
}

// sqrt(mean (t - r)^2) over the pixels the reference covers and RGB: the record's rmse,
// computed here on its own.
static double rmse(const std::vector<float>& t, const std::vector<float>& r) {
  double se = 0;
  size_t n = 0;
  for (size_t i = 0; i + 3 < r.size(); i += 4) {
    if (!(r[i + 3] > 0)) continue;
    for (int c = 0; c < 3; ++c) se += (double(t[i + c]) - r[i + c]) * (double(t[i + c]) - r[i + c]), ++n;
  }
  return std::sqrt(se / double(n));
}

TEST(ToolRecord, FinalIsDirectPlusIndirectAndErrorsAreItsImages) {
  const int w = 48, h = 32, rsm = 16, n = 4;
  fs::path dir = run_tool(
      fmt::format(
          "--scene glossy-ring --backend tiled --resolution {}x{} --rsm {} --interleave {} --frames 1 --warmup 0", w, h,
          rsm, n),
      "final");
  json run = read_json(dir / "r.json")["runs"][0];
  auto image = [&](const char* kind) {
    return read_image(dir / "img" / fmt::format("glossy-ring_{}.exr", kind), w, h);
  };
  std::vector<float> direct = image("tiled_direct"), indirect = image("tiled_indirect"), final = image("tiled_final");
  size_t differ = 0, lit = 0;
  for (size_t i = 0; i < final.size(); ++i) {
    if (i % 4 == 3) continue;
    differ += final[i] != direct[i] + indirect[i];
    lit += direct[i] > 0 && indirect[i] > 0;
  }
  EXPECT_EQ(differ, 0u) << "channels of the final image that are not direct + indirect";
  EXPECT_GT(lit, size_t(w * h)) << "channels with both direct and indirect light";

  // The references the errors are against, rendered here: exact (interleave 1) and interleaved.
  Scene scene = load_scene("glossy-ring");
  FrameSettings s = small_frame(scene, w, h, rsm, 1);
  Rendered exact = render_checked(scene, s, "reference");
  s.interleave = n;
  Rendered interleaved = render_checked(scene, s, "reference");
  EXPECT_EQ(image("reference_exact_indirect"), exact.indirect) << "the reference differs across processes";
  const json& e = run["error"];
  EXPECT_NEAR(e["indirect"]["rmse"].get<double>(), rmse(indirect, exact.indirect),
              1e-9 * rmse(indirect, exact.indirect));
  EXPECT_NEAR(e["final"]["rmse"].get<double>(), rmse(final, exact.final_image), 1e-9 * rmse(final, exact.final_image));
  EXPECT_NEAR(e["indirect_vs_interleaved_reference"]["rmse"].get<double>(), rmse(indirect, interleaved.indirect),
              1e-9 * rmse(indirect, interleaved.indirect));
  EXPECT_GT(rmse(final, exact.final_image), 0);

  // The VPL statistics are the averages of the count images (R tested, G false positives,
  // B accepted) over the covered pixels.
  const json& stats = run["stats"];
  for (const char* lobe : {"all", "diffuse", "glossy"}) {
    std::vector<float> counts =
        image(lobe == std::string("all") ? "tiled_counts" : fmt::format("tiled_counts_{}", lobe).c_str());
    double tested = 0, fp = 0;
    size_t covered = 0, inconsistent = 0;
    for (size_t i = 0; i + 3 < counts.size(); i += 4) {
      if (!(counts[i + 3] > 0)) continue;
      ++covered, tested += counts[i], fp += counts[i + 1];
      inconsistent += counts[i] != counts[i + 1] + counts[i + 2];
    }
    EXPECT_EQ(inconsistent, 0u) << lobe << ": pixels where tested != false positives + accepted";
    EXPECT_EQ(stats["covered_pixels"].get<size_t>(), covered) << lobe;
    const json& rec = lobe == std::string("all") ? stats : stats[lobe];
    EXPECT_DOUBLE_EQ(rec["vpls_per_pixel"].get<double>(), tested / double(covered)) << lobe;
    EXPECT_DOUBLE_EQ(rec["fp_vpls_per_pixel"].get<double>(), fp / double(covered)) << lobe;
    EXPECT_GT(tested, fp) << lobe;
    EXPECT_GT(fp, 0) << lobe;
  }
  fs::remove_all(dir);
}

// --seeds 8 on the real tool: error.seeds holds k = 1, 2, 4, 8; k = 1 is the run's own image;
// each entry is the error of the mean of seeds seed .. seed + k - 1, rendered again here; and
// at interleave 1 (the reference's) the mean converges to the reference, its rmse falling as
// 1 / sqrt(k) in expectation: log-log slope -1/2. Over 4 points of fixed seeds (deterministic)
// this draw gives -0.90; seeds that repeat or correlate flatten it (one seed for all: 0), so it
// is asserted below -0.3, and above -1.2 (a mean of k frames cannot beat 1/k by much).
TEST(ToolRecord, SeedsGiveTheErrorOfTheKSeedMean) {
  const int w = 32, h = 24, rsm = 16, seeds = 8;
  fs::path dir = run_tool(
      fmt::format("--scene glossy-ring --backend unculled --resolution {}x{} --rsm {} --interleave 1 --frames 1 "
                  "--warmup 0 --seed 5 --seeds {}",
                  w, h, rsm, seeds),
      "seeds");
  json run = read_json(dir / "r.json")["runs"][0];
  const json& e = run["error"];
  ASSERT_TRUE(e.contains("seeds"));
  ASSERT_EQ(e["seeds"].size(), 4u);
  EXPECT_EQ(e["seeds"][0]["rmse"].get<double>(), e["indirect"]["rmse"].get<double>()) << "k = 1 is the run's image";

  Scene scene = load_scene("glossy-ring");
  FrameSettings s = small_frame(scene, w, h, rsm, 1);
  Rendered exact = render_checked(scene, s, "reference");
  std::vector<double> sum(exact.indirect.size(), 0.0), ks, errors;
  for (int k = 1; k <= seeds; ++k) {
    s.seed = 5 + uint32_t(k - 1);
    Rendered r = render_checked(scene, s, "unculled");
    for (size_t i = 0; i < sum.size(); ++i) sum[i] += r.indirect[i];
    if (k & (k - 1)) continue;
    std::vector<float> mean(sum.size());
    for (size_t i = 0; i < sum.size(); ++i) mean[i] = float(sum[i] / k);
    const json& entry = e["seeds"][ks.size()];
    EXPECT_EQ(entry["k"].get<int>(), k);
    double expected = rmse(mean, exact.indirect);
    EXPECT_NEAR(entry["rmse"].get<double>(), expected, 1e-9 * expected) << "k = " << k;
    ks.push_back(std::log(double(k))), errors.push_back(std::log(entry["rmse"].get<double>()));
  }
  double mk = 0, me = 0, skk = 0, ske = 0;
  for (size_t i = 0; i < ks.size(); ++i) mk += ks[i] / ks.size(), me += errors[i] / ks.size();
  for (size_t i = 0; i < ks.size(); ++i) skk += (ks[i] - mk) * (ks[i] - mk), ske += (ks[i] - mk) * (errors[i] - me);
  double slope = ske / skk;
  std::printf("[ seeds ] log-log slope of the K-seed mean's rmse over K = 1..%d: %.3f\n", seeds, slope);
  EXPECT_GT(slope, -1.2);
  EXPECT_LT(slope, -0.3);
  fs::remove_all(dir);
}
