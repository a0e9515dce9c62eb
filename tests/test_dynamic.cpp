// Dynamic scenes: frames that depend on nothing but their instant and seed (bit-identical to a
// fresh render of that instant), and the temporal metrics. Track interpolation: test_scene.cpp.
#include "error.h"
#include "gpu.h"
#include "images.h"
#include "parameters.h"

#include <cstring>
#include <filesystem>
#include <fmt/core.h>
#include <unistd.h>

using namespace slc;
using namespace slc::test;

static bool bit_identical(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// Small frames for lavapipe.
static FrameSettings frame_of(const Scene& scene, int n = 4) { return small_frame(scene, 64, 40, 16, n); }

struct Captured {
  std::vector<std::vector<float>> indirect, final_image;
};

static Rendered render_sequence(const Scene& scene, const FrameSettings& s, const std::string& backend, int frames,
                                double time, double step, Captured& out) {
  RenderHooks hooks;
  size_t n = size_t(s.width) * s.height * 4;
  hooks.on_frame = [&](int, const Frontend& f) {
    const float* i = static_cast<const float*>(f.indirect.data);
    const float* c = static_cast<const float*>(f.final_image.data);
    out.indirect.emplace_back(i, i + n);
    out.final_image.emplace_back(c, c + n);
  };
  return render(device(), scene, frame_config(s, scene_effects(scene), {}, {frames, 1, time, step}), backend, hooks);
}

class AnimatedScene : public ::testing::TestWithParam<std::string> {};

// Frame k of a sequence (light swung, or ring turned, since the frame before) equals a fresh
// single-frame render of its instant with its seed: nothing carries over between frames.
TEST_P(AnimatedScene, EveryFrameEqualsAFreshRenderOfItsInstant) {
  Scene scene = load_scene(GetParam());
  FrameSettings s = frame_of(scene);
  s.seed = 11;
  double step = scene.animation->frame_step * 1.5;
  uint32_t before = *device().validation_messages;
  Captured seq;
  Rendered r = render_sequence(scene, s, "tiled", 3, 0.25, step, seq);
  ASSERT_EQ(seq.indirect.size(), 3u);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_TRUE(bit_identical(r.indirect, seq.indirect[0])) << "the record holds frame 0";
  EXPECT_EQ(std::count(r.passes.begin(), r.passes.end(), "upload"), animates_meshes(scene) ? 1 : 0);
  for (int k = 1; k < 3; ++k) {
    SCOPED_TRACE(k);
    EXPECT_FALSE(bit_identical(seq.indirect[k], seq.indirect[k - 1])) << "the scene must change between frames";
    EXPECT_EQ(r.frames[k].time, 0.25 + k * step);
    EXPECT_EQ(r.frames[k].seed, frame_seed(11, k));
    FrameSettings fresh = s;
    fresh.seed = frame_seed(11, k);
    Rendered one =
        render(device(), scene, frame_config(fresh, scene_effects(scene), {}, {.time = 0.25 + k * step}), "tiled");
    EXPECT_TRUE(bit_identical(one.indirect, seq.indirect[k]));
    EXPECT_TRUE(bit_identical(one.final_image, seq.final_image[k]));
    EXPECT_EQ(one.vpls.vpls, r.frames[k].vpls.vpls);
    EXPECT_EQ(one.vpls.glossy, r.frames[k].vpls.glossy);
    // And a static snapshot of that instant renders the same frame too.
    Rendered snap =
        render(device(), scene_at(scene, 0.25 + k * step), frame_config(fresh, scene_effects(scene)), "tiled");
    EXPECT_TRUE(bit_identical(snap.indirect, seq.indirect[k]));
  }
  // Same seed: the same sequence, frame by frame.
  Captured again;
  render_sequence(scene, s, "tiled", 3, 0.25, step, again);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(bit_identical(seq.indirect[k], again.indirect[k])) << k;
    EXPECT_TRUE(bit_identical(seq.final_image[k], again.final_image[k])) << k;
  }
  EXPECT_EQ(*device().validation_messages, before);
}

INSTANTIATE_TEST_SUITE_P(Dynamic, AnimatedScene, ::testing::Values("cornell-box-swing", "glossy-ring-turning"),
                         [](const auto& info) {
                           return info.param == "cornell-box-swing" ? std::string("Swing") : std::string("Turning");
                         });

static nlohmann::json run_one(RunOptions o) { return run_options(o).at(0); }

static RunOptions small_run(const std::string& scene, const std::string& backend) {
  RunOptions o;
  o.scene = scene;
  o.backends = {backend};
  o.width = 64, o.height = 40, o.rsm = 16, o.interleave = 4;
  o.warmup = 0;
  return o;
}

// slcbench run --time T renders the frame a sequence renders at T (with that frame's seed),
// and the results record every frame.
TEST(Dynamic, TimeOptionEqualsTheSequencesFrame) {
  namespace fs = std::filesystem;
  fs::path dir = fs::temp_directory_path() / fmt::format("slc_dynamic_{}", getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  uint32_t before = *device().validation_messages;
  RunOptions o = small_run("glossy-ring-turning", "tiled");
  o.frames = 3, o.seed = 5, o.errors = false, o.per_frame_stats = true;
  nlohmann::json seq = run_one(o);
  EXPECT_EQ(seq["parameters"]["time"], 0.0);
  EXPECT_EQ(seq["parameters"]["time_step"], 0.25);
  EXPECT_EQ(seq["animation"]["targets"], nlohmann::json::array({"meshes[ring].rotation"}));
  EXPECT_FALSE(seq.contains("temporal")) << "no single reference for a moving scene";
  ASSERT_EQ(seq["frames"].size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const nlohmann::json& f = seq["frames"][k];
    EXPECT_EQ(f["time"], 0.25 * k);
    EXPECT_EQ(f["seed"], frame_seed(5, k));
    EXPECT_TRUE(f["times_ms"].contains("upload"));
    EXPECT_GT(f["times_ms"]["frame"].get<double>(), 0);
    EXPECT_GT(f["vpls"]["generated"].get<int>(), 0);
    EXPECT_GT(f["stats"]["vpls_per_pixel"].get<double>(), 0);
  }
  EXPECT_EQ(seq["frames"][0]["stats"], seq["stats"]) << "the record's stats frame is frame 0";
  EXPECT_EQ(seq["frames"][0]["vpls"]["glossy"], seq["vpls"]["glossy"]);

  Captured captured;
  Scene scene = load_scene("glossy-ring-turning");
  FrameSettings s = resolve(o).frame.settings;
  render_sequence(scene, s, "tiled", 3, 0, 0.25, captured);
  RunOptions at = o;
  at.frames = 1, at.time = 0.5, at.seed = frame_seed(5, 2), at.per_frame_stats = false;
  at.images = dir.string();
  nlohmann::json one = run_one(at);
  int w = 0, h = 0;
  std::vector<float> image = read_exr(one["images"]["indirect"].get<std::string>(), w, h);
  EXPECT_TRUE(bit_identical(image, captured.indirect[2]));
  EXPECT_EQ(one["stats"], seq["frames"][2]["stats"]);
  EXPECT_EQ(*device().validation_messages, before);
  fs::remove_all(dir);
}

// A static scene over frames with their own seeds: the stochastic estimate flickers, the
// exact sum does not, and the running mean converges towards the exact reference.
TEST(Dynamic, TemporalMetricsOfAStaticScene) {
  uint32_t before = *device().validation_messages;
  RunOptions o = small_run("cornell-box", "tiled");
  o.backends = {"reference", "tiled"};
  o.interleave = 1, o.frames = 8;
  o.error_bound = 1e-2f;  // 20x the scene's delta: most VPLs are culled stochastically
  std::vector<nlohmann::json> runs = run_options(o);
  ASSERT_EQ(runs.size(), 2u);
  for (const nlohmann::json& r : runs) {
    SCOPED_TRACE(r["backend"].get<std::string>());
    ASSERT_TRUE(r.contains("temporal"));
    const nlohmann::json& flicker = r["temporal"]["flicker"];
    const nlohmann::json& rmse = r["temporal"]["running_mean_rmse"];
    ASSERT_EQ(flicker.size(), 8u);
    ASSERT_EQ(rmse.size(), 8u);
    EXPECT_TRUE(flicker[0].is_null());
    EXPECT_EQ(r["frames"][0]["seed"], 1);
    EXPECT_FALSE(std::count(r["passes"].begin(), r["passes"].end(), "upload")) << "no upload for a static scene";
    bool exact = r["backend"] == "reference";
    for (int k = 1; k < 8; ++k) {
      if (exact)
        EXPECT_EQ(flicker[k].get<double>(), 0) << k;
      else
        EXPECT_GT(flicker[k].get<double>(), 1e-3) << k;
    }
    if (exact) {
      EXPECT_LT(rmse[7].get<double>(), 1e-6);
    } else {
      // The mean of k independent frames has rmse ~ 1 / sqrt(k) (results/README.md): the
      // least-squares slope of log rmse over log k is -1/2 in expectation. Over 8 frames one
      // draw of the seeds gives -0.79 here (fixed seeds: deterministic); the bugs the bound is
      // for make frames correlated, which flattens the slope (the same seed every frame: 0), so
      // it is asserted below -0.35 (above -1: faster than 1/k would be no Monte Carlo mean).
      double mk = 0, me = 0, skk = 0, ske = 0;
      for (int k = 0; k < 8; ++k) mk += std::log(k + 1.0) / 8, me += std::log(rmse[k].get<double>()) / 8;
      for (int k = 0; k < 8; ++k) {
        double dk = std::log(k + 1.0) - mk;
        skk += dk * dk, ske += dk * (std::log(rmse[k].get<double>()) - me);
      }
      std::printf("[ dynamic ] log-log slope of the running mean's rmse over 8 frames: %.3f\n", ske / skk);
      EXPECT_GT(ske / skk, -1.0);
      EXPECT_LT(ske / skk, -0.35);
      EXPECT_NEAR(rmse[0].get<double>(), r["error"]["indirect"]["rmse"].get<double>(), 1e-9)
          << "frame 0 is the record's frame";
    }
  }
  EXPECT_EQ(*device().validation_messages, before);
}

// The timeline's values are checked once, by the parameter table (render takes them as checked).
TEST(Dynamic, BadTimelineNamesTheOption) {
  auto message = [&](const std::string& flag, const std::string& text) {
    for (const Parameter& p : parameters())
      if (p.flag == flag) try {
          checked_text(p, text, flag);
        } catch (const Error& e) {
          return std::string(e.what());
        }
    return std::string("(no error)");
  };
  EXPECT_NE(message("--time-step", "-0.5").find("--time-step: -0.5"), std::string::npos);
  EXPECT_NE(message("--time", "nan").find("--time: nan"), std::string::npos);
  EXPECT_NE(message("--time-step", "inf").find("--time-step: inf"), std::string::npos);
  EXPECT_NE(message("--frames", "0").find("--frames: 0"), std::string::npos);
  EXPECT_NE(message("--warmup", "-1").find("--warmup: -1"), std::string::npos);
}
