// The stochastic light culling core on the GPU, end to end: the Russian-roulette
// estimate is unbiased (its mean over seeds converges to the exact sum like 1 / sqrt(K)) while
// fixed-range culling is biased; scaled scenes scale; hard alphas stay finite; frames are
// deterministic per seed; the GPU's per-VPL bounds equal slc::vpl_bounds in C++ float.
#include "gpu.h"
#include "metrics.h"
#include "slc_math.h"

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

using slc::test::device;

// One front end + backend + timer kept for many frames (render() would rebuild them per call).
struct Session {
  slc::Device& d;
  const slc::Scene& scene;
  slc::Frontend f;
  std::unique_ptr<slc::Backend> backend;
  slc::GpuTimer timer;
  uint32_t messages;
  Session(const slc::Scene& s, const slc::FrameSettings& settings, const std::string& name)
      : d(device()), scene(s), messages(*d.validation_messages) {
    f = slc::create_frontend(d, scene, settings, slc::scene_effects(scene));
    backend = slc::create_backend(d, name, f.layout, backend_options({}, f.layout));
    timer = slc::create_timer(d, 64);
  }
  ~Session() {
    EXPECT_EQ(*d.validation_messages, messages) << "validation layer messages";
    backend.reset();
  }
  // Indirect image (screen layout, RGBA) of the frame with SEED.
  std::vector<float> frame(uint32_t seed, bool stats = false) {
    slc::set_frame(f, scene, seed);
    slc::render_frame(d, f, *backend, timer, stats);
    const float* p = static_cast<const float*>(f.indirect.data);
    return std::vector<float>(p, p + size_t(f.settings.width) * f.settings.height * 4);
  }
  // Fraction of the (VPL, pixel) pairs that the RR test rejected in the last stats frame.
  double rejected_fraction() const {
    const uint32_t* s = static_cast<const uint32_t*>(f.stats.data);
    uint64_t tested = 0, accepted = 0;
    for (size_t i = 0; i < size_t(f.layout.shading_width) * f.layout.shading_height; ++i)
      tested += s[4 * i] + s[4 * i + 2], accepted += s[4 * i + 1] + s[4 * i + 3];  // both lobes
    return tested ? 1.0 - double(accepted) / double(tested) : 0.0;
  }
};

slc::FrameSettings cornell_frame(const slc::Scene& scene) {
  slc::FrameSettings s = slc::test::small_frame(scene, 64, 48, 16, 1);
  // 20x the scene's default: the RR test rejects ~2/3 of the (VPL, pixel) pairs, and one
  // frame's mean relative bias still has a standard deviation of only ~1.5% (at delta 0.5,
  // 98% rejected, it is ~40%: 256 frames could not resolve a 1% bias).
  s.delta = 0.01f;
  return s;
}

struct Convergence {
  std::vector<double> k, rmse, bias;
  double frame_bias_std = 0;  // standard deviation of one frame's mean relative bias
};

// Mean over seeds 1..K_MAX of the indirect image; RMSE and mean relative bias against REF at K = 1, 2, 4, ...
Convergence converge(Session& s, const std::vector<float>& ref, uint32_t k_max) {
  Convergence c;
  std::vector<double> sum(ref.size(), 0.0);
  std::vector<float> mean(ref.size());
  double b1 = 0, b2 = 0;
  for (uint32_t k = 1; k <= k_max; ++k) {
    std::vector<float> img = s.frame(k);
    EXPECT_TRUE(slc::test::all_finite(img)) << "seed " << k;
    double b = slc::image_error(img, ref).mean_rel_bias;
    b1 += b, b2 += b * b;
    for (size_t i = 0; i < img.size(); ++i) sum[i] += img[i];
    if ((k & (k - 1)) != 0) continue;
    for (size_t i = 0; i < img.size(); ++i) mean[i] = float(i % 4 == 3 ? ref[i] : sum[i] / k);
    slc::ImageError e = slc::image_error(mean, ref);
    c.k.push_back(k), c.rmse.push_back(e.rmse), c.bias.push_back(e.mean_rel_bias);
  }
  b1 /= k_max, b2 /= k_max;
  c.frame_bias_std = std::sqrt(std::max(0.0, b2 - b1 * b1) * k_max / std::max(1.0, k_max - 1.0));
  return c;
}

// The exact reference of the frame, for the seed means to converge to.
static std::vector<float> reference_image(const slc::Scene& scene, const slc::FrameSettings& settings) {
  Session r(scene, settings, "reference");
  return r.frame(1);
}

TEST(Core, StochasticMeanConvergesToReference) {
  slc::Scene scene = slc::load_scene("cornell-box");
  slc::FrameSettings settings = cornell_frame(scene);
  std::vector<float> ref = reference_image(scene, settings);
  Session s(scene, settings, "unculled");
  s.frame(1, true);
  double rejected = s.rejected_fraction();
  std::printf("[core] unculled, delta %g: %.1f%% of (VPL, pixel) pairs rejected\n", settings.delta, 100 * rejected);
  EXPECT_GT(rejected, 0.5) << "delta too small: RR culls too little for the test to mean anything";

  Convergence c = converge(s, ref, 256);
  for (size_t i = 0; i < c.k.size(); ++i)
    std::printf("[core] stochastic K %4.0f: rmse %.4g, mean rel bias %+.4f%%\n", c.k[i], c.rmse[i], 100 * c.bias[i]);
  double slope = slc::test::log_log_slope(c.k, c.rmse);
  double sigma = c.frame_bias_std / std::sqrt(c.k.back());
  std::printf(
      "[core] stochastic log-log slope of rmse over K: %.3f; one frame's bias std %.2f%%, so %.3f%% at K = %.0f\n",
      slope, 100 * c.frame_bias_std, 100 * sigma, c.k.back());
  EXPECT_GT(slope, -0.65);
  EXPECT_LT(slope, -0.35);
  EXPECT_LT(c.rmse.back(), 0.125 * c.rmse.front());  // ~1/16 expected at K = 256
  EXPECT_LT(std::abs(c.bias.back()), 0.01);
  EXPECT_LT(std::abs(c.bias.back()), 5 * sigma);  // and within the statistics of the estimate
}

TEST(Core, FixedRangeBiasDoesNotFall) {
  slc::Scene scene = slc::load_scene("cornell-box");
  slc::FrameSettings settings = cornell_frame(scene);
  std::vector<float> ref = reference_image(scene, settings);
  settings.fixed_range = true;
  Session s(scene, settings, "unculled");
  Convergence c = converge(s, ref, 256);
  std::printf("[core] fixed range: mean rel bias %+.3f%% at K = 1, %+.3f%% at K = 256; rmse %.4g and %.4g\n",
              100 * c.bias.front(), 100 * c.bias.back(), c.rmse.front(), c.rmse.back());
  EXPECT_LT(c.bias.front(), -0.01);
  EXPECT_EQ(c.bias.front(), c.bias.back());  // deterministic: xi = 1 whatever the seed
  EXPECT_EQ(c.rmse.front(), c.rmse.back());
}

// The scene scaled by S, dmin with it, delta / S^2: the same VPLs pass, the image is 1 / S^2 times.
TEST(Core, ScaledSceneScalesImage) {
  slc::Scene scene = slc::load_scene("cornell-box");
  slc::FrameSettings settings = cornell_frame(scene);
  for (std::string backend : {"reference", "unculled"}) {
    slc::Rendered base = slc::test::render_checked(scene, settings, backend);
    ASSERT_TRUE(slc::test::all_finite(base.indirect));
    for (float s : {1e-3f, 1e3f}) {
      slc::Scene scaled = scene;
      slc::scale_scene(scaled, s);
      slc::FrameSettings ss = settings;
      ss.dmin = scaled.defaults.dmin;
      ss.delta = settings.delta / (s * s);
      slc::Rendered r = slc::test::render_checked(scaled, ss, backend);
      EXPECT_EQ(r.vpls.vpls, base.vpls.vpls) << backend << " scale " << s;
      EXPECT_TRUE(slc::test::all_finite(r.indirect)) << backend << " scale " << s;
      EXPECT_TRUE(slc::test::all_finite(r.final_image)) << backend << " scale " << s;
      std::vector<float> back = r.indirect;
      for (size_t i = 0; i < back.size(); ++i)
        if (i % 4 != 3) back[i] *= s * s;
      double e = slc::test::relative_rmse(back, base.indirect);
      std::printf("[core] %s, scene x %g: relative rmse of s^2 * image vs original %.3g\n", backend.c_str(), s, e);
      EXPECT_LT(e, 1e-3) << backend << " scale " << s;
    }
  }
}

TEST(Core, HardAlphasStayFinite) {
  slc::Scene ring = slc::load_scene("glossy-ring");
  for (float alpha : {1e-4f, 1.f}) {
    slc::Scene scene = ring;
    for (auto& m : scene.materials)
      if (std::max({m.f0.x, m.f0.y, m.f0.z}) > 0) m.alpha = alpha;
    slc::FrameSettings s = slc::test::small_frame(scene, 64, 36, 32, 1);
    for (std::string backend : {"reference", "unculled"}) {
      slc::Rendered r = slc::test::render_checked(scene, s, backend);
      EXPECT_TRUE(slc::test::all_finite(r.indirect)) << backend << " alpha " << alpha;
      EXPECT_TRUE(slc::test::all_finite(r.final_image)) << backend << " alpha " << alpha;
      double sum = 0;
      for (size_t i = 0; i < r.indirect.size(); i += 4) sum += r.indirect[i];
      EXPECT_GT(sum, 0) << backend << " alpha " << alpha << ": no indirect light at all";
      EXPECT_GT(r.vpls.glossy, 0u);
    }
  }
}

TEST(Core, SameSeedSameImage) {
  slc::Scene scene = slc::load_scene("cornell-box");
  slc::FrameSettings settings = cornell_frame(scene);
  settings.seed = 5;
  for (std::string backend : {"reference", "unculled"}) {
    slc::Rendered a = slc::test::render_checked(scene, settings, backend);
    slc::Rendered b = slc::test::render_checked(scene, settings, backend);
    ASSERT_EQ(a.indirect.size(), b.indirect.size());
    EXPECT_EQ(memcmp(a.indirect.data(), b.indirect.data(), a.indirect.size() * sizeof(float)), 0) << backend;
    ASSERT_EQ(a.counts.all.size(), b.counts.all.size());
    EXPECT_EQ(memcmp(a.counts.all.data(), b.counts.all.data(), a.counts.all.size() * sizeof(float)), 0) << backend;
    EXPECT_EQ(a.vpls.vpls, b.vpls.vpls);
    EXPECT_EQ(a.vpls.diffuse, b.vpls.diffuse);
    EXPECT_EQ(a.vpls.glossy, b.vpls.glossy);
    EXPECT_EQ(a.vpls.texels_dropped, b.vpls.texels_dropped);
  }
}

TEST(Core, DifferentSeedsDifferentImages) {
  slc::Scene scene = slc::load_scene("cornell-box");
  slc::FrameSettings settings = cornell_frame(scene);
  Session s(scene, settings, "unculled");
  std::vector<float> a = s.frame(1);
  std::vector<gpu::Vpl> va = slc::read_vpls(s.f);  // xi in flux.w
  std::vector<float> b = s.frame(2);
  std::vector<gpu::Vpl> vb = slc::read_vpls(s.f);
  ASSERT_EQ(va.size(), vb.size());
  ASSERT_GT(va.size(), 100u);
  size_t same_xi = 0;
  for (size_t j = 0; j < va.size(); ++j) {
    same_xi += va[j].flux.w == vb[j].flux.w;
    EXPECT_EQ(va[j].flux.w, slc::vpl_xi(1, uint32_t(j)));
    EXPECT_EQ(vb[j].flux.w, slc::vpl_xi(2, uint32_t(j)));
  }
  EXPECT_LT(same_xi, 3u) << "of " << va.size() << " VPLs";
  size_t differ = 0, covered = 0;
  for (size_t i = 0; i < a.size(); i += 4) {
    if (!(a[i + 3] > 0)) continue;
    ++covered;
    differ += a[i] != b[i] || a[i + 1] != b[i + 1] || a[i + 2] != b[i + 2];
  }
  std::printf("[core] seeds 1 and 2: %zu of %zu xi equal, %zu of %zu pixels differ\n", same_xi, va.size(), differ,
              covered);
  EXPECT_GT(differ, covered / 2);
}

// The GPU pass's volumes against slc::vpl_bounds in C++ float on the VPLs it read.
void expect_bounds_match(const std::string& scene_name, bool fixed_range, uint32_t bounds) {
  slc::Scene scene = slc::load_scene(scene_name);
  slc::FrameSettings settings = slc::test::small_frame(scene, 32, 24, 32, 1);
  settings.fixed_range = fixed_range, settings.bounds = bounds;
  settings.seed = 11;
  Session s(scene, settings, "unculled");
  s.frame(settings.seed);
  std::vector<gpu::Vpl> vpls = slc::read_vpls(s.f);
  std::vector<gpu::VplBounds> gpu_bounds = slc::read_bounds(s.f);
  ASSERT_EQ(vpls.size(), gpu_bounds.size());
  ASSERT_GT(vpls.size(), 100u);
  float delta = s.f.data.culling.x, extent = s.f.data.culling.z;
  double worst = 0;
  size_t spheroids = 0, failures = 0;
  for (size_t j = 0; j < vpls.size(); ++j) {
    float xi = fixed_range ? 1.f : slc::vpl_xi(settings.seed, uint32_t(j));
    slc::VplT<float> v = slc::unpack_vpl<float>(vpls[j]);
    gpu::VplBounds c = slc::vpl_bounds(v, xi, delta, extent, bounds), g = gpu_bounds[j];
    spheroids += c.axis.w > 0;
    double pos_mag = slc::max3(glm::abs(v.pos)) + std::max(c.sphere.w, c.shape.x);
    const glm::vec4 *cf = &c.sphere, *gf = &g.sphere;
    for (int f = 0; f < 6; ++f)
      for (int l = 0; l < 4; ++l) {
        // Floors as in test_glsl_mirror.cpp: coordinates to 1e-6 of max|q| + radius, unit axes
        // to 1e-6, stretch-row offsets to 1e-6 of the terms of -dot(row, centre).
        double floor = 1e-30;
        if (f == 0 || f == 2) floor = 1e-6 * pos_mag;
        if (f == 1) floor = 1e-6;
        if (f >= 3) floor = std::max(1e-30, 1e-6 * glm::length(glm::vec3(cf[f])) * (l == 3 ? pos_mag : 1.0));
        double a = gf[f][l], b = cf[f][l];
        double rel = std::abs(a - b) / std::max({std::abs(a), std::abs(b), floor});
        worst = std::max(worst, rel);
        if (!(rel <= 1e-5) && ++failures <= 10)
          ADD_FAILURE() << scene_name << " VPL " << j << " field " << f << "." << l << ": gpu " << a << " c++ " << b;
        EXPECT_TRUE(std::isfinite(a)) << scene_name << " VPL " << j;
      }
  }
  const char* names[] = {"ellipsoid", "spheroid", "sphere"};
  std::printf("[core] %s%s, %s bounds: %zu VPLs (%zu ellipsoids), max rel diff of GPU bounds vs C++ %.3g\n",
              scene_name.c_str(), fixed_range ? ", fixed range" : "", names[bounds], vpls.size(), spheroids, worst);
}

TEST(Core, GpuBoundsEqualCpp) {
  expect_bounds_match("cornell-box", false, SLC_BOUNDS_ELLIPSOID);
  expect_bounds_match("glossy-ring", false, SLC_BOUNDS_ELLIPSOID);
  expect_bounds_match("glossy-ring", true, SLC_BOUNDS_ELLIPSOID);
  expect_bounds_match("glossy-ring", false, SLC_BOUNDS_SPHEROID);
  expect_bounds_match("glossy-ring", false, SLC_BOUNDS_SPHERE);
}

}  // namespace
