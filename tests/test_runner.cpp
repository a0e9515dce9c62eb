// Metrics on images with known answers; the stats frame against a CPU recount; a sweep that
// is interrupted and resumed gives the file an uninterrupted one gives.
#include "error.h"
#include "gpu.h"
#include "metrics.h"
#include "slc_math.h"
#include "sweep.h"

#include <filesystem>
#include <fmt/core.h>
#include <cmath>
#include <fstream>
#include <unistd.h>

using namespace slc;
using namespace slc::test;

static std::vector<float> constant_image(size_t pixels, float value) {
  std::vector<float> v(pixels * 4, value);
  for (size_t i = 3; i < v.size(); i += 4) v[i] = 1;
  return v;
}

TEST(Metrics, KnownAnswers) {
  std::vector<float> ref = constant_image(100, 2.0f), test = constant_image(100, 2.5f);
  ImageError e = image_error(test, ref);
  EXPECT_NEAR(e.rmse, 0.5, 1e-9);
  EXPECT_NEAR(e.rel_mse, 0.25 / (4.0 + kRelMseEpsilon), 1e-9);
  EXPECT_NEAR(e.mean_rel_bias, 0.25, 1e-9);
  EXPECT_NEAR(e.max_abs, 0.5, 1e-9);
  EXPECT_EQ(e.pixels, 100u);
  // Zero-mean noise: RMSE is its amplitude, bias 0; pixels without geometry do not count.
  for (size_t p = 0; p < 100; ++p)
    for (int c = 0; c < 3; ++c) test[p * 4 + c] = 2.0f + (p % 2 ? 0.1f : -0.1f);
  test[4 * 50 + 0] = 1000, ref[4 * 50 + 3] = 0;
  e = image_error(test, ref);
  EXPECT_NEAR(e.rmse, 0.1, 1e-6);
  EXPECT_NEAR(e.mean_rel_bias, 0.1 / 198, 1e-6);  // 50 pixels +0.1, 49 pixels -0.1, over 2 * 99
  EXPECT_EQ(e.pixels, 99u);
  EXPECT_NEAR(e.max_abs, 0.1, 1e-6);
}

TEST(Metrics, StatsFrameEqualsCpuRecount) {
  Scene scene = load_scene("glossy-ring");
  FrameSettings s = small_frame(scene, 48, 32, 16, 4);
  Device& d = device();
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  auto backend = create_backend(d, "unculled", f.layout, {});
  GpuTimer timer = create_timer(d, 64);
  render_frame(d, f, *backend, timer, true);
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  std::vector<gpu::GSample> samples = read_samples(f);
  const uint32_t* stats = static_cast<const uint32_t*>(f.stats.data);
  uint32_t n = f.layout.interleave;
  uint64_t gpu_tested = 0, gpu_accepted = 0, cpu_tested = 0, cpu_accepted = 0, near_boundary = 0;
  for (uint32_t y = 0; y < f.layout.shading_height; ++y)
    for (uint32_t x = 0; x < f.layout.shading_width; ++x) {
      size_t i = size_t(y) * f.layout.shading_width + x;
      gpu_tested += stats[2 * i], gpu_accepted += stats[2 * i + 1];
      const gpu::GSample& g = samples[i];
      if (!(g.pos_depth.w > 0)) continue;
      const Material& m = scene.materials[size_t(g.normal_mat.w)];
      glm::vec3 p(g.pos_depth), nz(g.normal_mat), eye(f.data.eye);
      uint32_t subset = x / f.layout.sub_width + n * (y / f.layout.sub_height);
      for (uint32_t j = subset; j < vpls.size(); j += n * n) {
        auto c = vpl_contribution(unpack_vpl<float>(vpls[j]), p, nz, glm::normalize(eye - p), m.diffuse, m.f0,
                                  std::max(m.alpha, float(SLC_ALPHA_MIN)), s.dmin);
        float xi = vpl_xi(s.seed, j);
        ++cpu_tested;
        cpu_accepted += rr_accept(xi, s.delta, c.d2, c.ibar);
        near_boundary += std::abs(xi * s.delta * c.d2 - c.ibar) <= 1e-4f * c.ibar;
      }
    }
  destroy_timer(d, timer);
  backend.reset();
  destroy_frontend(f);
  EXPECT_EQ(gpu_tested, cpu_tested);
  EXPECT_GT(cpu_accepted, 0u);
  EXPECT_LT(cpu_accepted, cpu_tested) << "the frame must exercise rejection";
  // GPU and CPU float may disagree only where the test is a coin flip at the boundary.
  EXPECT_LE(std::llabs(int64_t(gpu_accepted) - int64_t(cpu_accepted)), int64_t(near_boundary));
}

// Timings, dates and image folders aside, the records must agree.
static nlohmann::json strip(nlohmann::json results) {
  results.erase("created");
  for (auto& r : results["runs"]) {
    r.erase("times_ms"), r.erase("frame_times_ms"), r.erase("images");
    for (auto& f : r["frames"]) f.erase("times_ms");
  }
  return results;
}

TEST(Sweep, InterruptedAndResumedEqualsUninterrupted) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / fmt::format("slc_sweep_{}", getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string plan = (dir / "plan.json").string();
  std::ofstream(plan) << R"({"scenes": ["cornell-box", "glossy-ring"], "backends": ["reference", "unculled"],
    "resolutions": ["32x24"], "rsm": [8], "interleave": [2], "bounds": ["ellipsoid", "sphere"], "frames": 1, "warmup": 0})";
  SweepOptions whole{plan, (dir / "whole.json").string(), "", ""};
  EXPECT_EQ(sweep(device(), whole), 0);
  std::ifstream whole_file(whole.out);
  nlohmann::json a = nlohmann::json::parse(whole_file);
  ASSERT_EQ(a["runs"].size(), 8u);

  // What a sweep killed during its fourth run leaves: the file as rewritten after the third.
  nlohmann::json partial = a;
  partial["runs"] = nlohmann::json::array({a["runs"][0], a["runs"][1], a["runs"][2]});
  SweepOptions resumed{plan, (dir / "resumed.json").string(), "", "", true};
  std::ofstream(resumed.out) << partial.dump(2);
  EXPECT_EQ(sweep(device(), resumed), 0);
  std::ifstream resumed_file(resumed.out);
  nlohmann::json b = nlohmann::json::parse(resumed_file);
  EXPECT_EQ(strip(a)["runs"], strip(b)["runs"]);
  EXPECT_FALSE(fs::exists(resumed.out + ".tmp"));
  fs::remove_all(dir);
}

TEST(Sweep, AFailedConfigurationIsRecordedAndTheSweepGoesOn) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / fmt::format("slc_sweepfail_{}", getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string plan = (dir / "plan.json").string();
  // The second scene is broken. The big frame's first G-buffer image takes 3/4 of the device's
  // memory, so the second one fails: the first must be given back (or the side is beyond the
  // device's image limit, which fails too).
  int side = int(std::sqrt(0.75 * double(device().info.device_local_bytes) / 16.0));
  std::ofstream(plan) << R"({"scenes": ["cornell-box", ")" << SLC_SOURCE_DIR << R"(/tests/data/scenes/nan.json"],
    "backends": ["unculled"], "resolutions": ["32x24", ")" << side << "x" << side << R"("], "rsm": [8],
    "frames": 1, "warmup": 0, "errors": false})";
  SweepOptions options{plan, (dir / "r.json").string(), "", ""};
  std::vector<uint64_t> heaps(std::begin(device().heap_used), std::end(device().heap_used));
  EXPECT_EQ(sweep(device(), options), 3);
  EXPECT_EQ(heaps, std::vector<uint64_t>(std::begin(device().heap_used), std::end(device().heap_used)))
      << "a failed configuration leaked device memory";
  std::ifstream file(options.out);
  nlohmann::json r = nlohmann::json::parse(file);
  ASSERT_EQ(r["runs"].size(), 4u);
  EXPECT_EQ(r["runs"][0]["status"], "ok");
  EXPECT_FALSE(r["runs"][0].contains("error"));
  for (int i = 1; i < 4; ++i) {
    EXPECT_EQ(r["runs"][i]["status"], "failed");
    EXPECT_FALSE(r["runs"][i]["error_message"].get<std::string>().empty());
  }
  fs::remove_all(dir);
}

TEST(Sweep, BadPlanNamesFileFieldAndValue) {
  namespace fs = std::filesystem;
  fs::path plan = fs::temp_directory_path() / fmt::format("slc_badplan_{}.json", getpid());
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    std::ofstream(plan) << text;
    try {
      expand_plan(plan.string());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(plan.string()), std::string::npos) << e.what();
    }
  };
  expect_error(R"({"scenes": ["cornell-box"], "colour": 1})", "colour");
  expect_error(R"({"backends": ["tiled"]})", "scenes");
  expect_error(R"({"scenes": ["cornell-box"], "backends": ["magic"]})", "magic");
  expect_error(R"({"scenes": ["cornell-box"], "rsm": [-4]})", "rsm: -4");
  expect_error(R"({"scenes": ["cornell-box"], "resolutions": ["wide"]})", "wide");
  expect_error(R"({"scenes": ["cornell-box"], "ranges": ["sometimes"]})", "sometimes");
  expect_error(R"({"scenes": [)", "malformed");
  fs::remove(plan);
}
