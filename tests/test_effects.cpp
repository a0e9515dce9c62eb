// Effect-driven passes (only what the run's effects call for is built, run and recorded), the
// radiometry of the front end end to end against an independent quadrature, and the asset
// scenes through every backend.
#include "assets.h"
#include "gpu.h"
#include "error.h"
#include "slc_math.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fmt/core.h>
#include <glm/gtc/type_ptr.hpp>
#include <map>

using namespace slc;
using namespace slc::test;
using nlohmann::json;

namespace {

// One frame of SCENE through run_all, as the CLI records it.
json run_record(const std::string& scene, const std::string& effects = "", const std::string& backend = "reference") {
  RunOptions o;
  o.scene = scene;
  o.backends = {backend};
  o.width = 32, o.height = 24, o.rsm = 16, o.interleave = 4;
  o.frames = 1, o.warmup = 0, o.errors = false;
  o.effects = effects;
  Device& d = device();
  uint32_t before = *d.validation_messages;
  std::vector<json> runs = run_options(o);
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages: " << scene << " " << effects;
  return runs.at(0);
}

bool has(const json& list, const std::string& name) {
  return std::find(list.begin(), list.end(), json(name)) != list.end();
}
bool any_contains(const json& list, const std::string& part) {
  for (auto& e : list)
    if (e.get<std::string>().find(part) != std::string::npos) return true;
  return false;
}

// The passes and their times agree: every timed pass is listed, and nothing else is timed.
void expect_consistent(const json& r) {
  for (auto& p : r["passes"]) EXPECT_TRUE(r["times_ms"].contains(p.get<std::string>())) << p;
  for (auto& [name, v] : r["times_ms"].items())
    if (name != "frame" && name != "backend") {
      EXPECT_TRUE(has(r["passes"], name)) << name << " timed, not listed";
    }
}

TEST(Effects, DiffuseSceneBuildsNoGlossyPasses) {
  for (const char* scene : {"cornell-box", "cornell-empty"}) {
    SCOPED_TRACE(scene);
    json r = run_record(scene);
    EXPECT_EQ(r["parameters"]["effects"], json({"direct", "diffuse"}));
    EXPECT_EQ(r["pipelines"], json({"raster", "vpl_generate:diffuse", "vpl_compact", "vpl_bounds:sphere", "vpl_floor",
                                    "interleave", "resolve", "direct_light"}));
    EXPECT_FALSE(any_contains(r["pipelines"], "glossy"));
    EXPECT_FALSE(any_contains(r["pipelines"], "spheroid"));
    for (const char* pass : {"gbuffer", "rsm", "vpl_generate", "vpl_bounds", "interleave", "direct", "resolve"})
      EXPECT_TRUE(has(r["passes"], pass)) << pass;
    EXPECT_EQ(r["vpls"]["glossy"], 0);
    EXPECT_GT(r["vpls"]["diffuse"], 0);
    EXPECT_EQ(r["vpls"]["slots"], 16 * 16) << "no glossy slots";
    expect_consistent(r);
  }
}

TEST(Effects, GlossySceneBuildsGlossyPasses) {
  json r = run_record("glossy-ring");
  EXPECT_EQ(r["parameters"]["effects"], json({"direct", "diffuse", "glossy"}));
  EXPECT_TRUE(has(r["pipelines"], "vpl_generate:diffuse+glossy"));
  EXPECT_TRUE(has(r["pipelines"], "vpl_bounds:sphere+spheroid"));
  EXPECT_GT(r["vpls"]["glossy"], 0);
  EXPECT_GT(r["vpls"]["diffuse"], 0);
  expect_consistent(r);

  // roughness-plane declares its effects: glossy VPLs only (its wall only receives).
  r = run_record("roughness-plane");
  EXPECT_EQ(r["parameters"]["effects"], json({"direct", "glossy"}));
  EXPECT_TRUE(has(r["pipelines"], "vpl_generate:glossy"));
  EXPECT_TRUE(has(r["pipelines"], "vpl_bounds:sphere+spheroid"));
  EXPECT_EQ(r["vpls"]["diffuse"], 0);
  EXPECT_GT(r["vpls"]["glossy"], 150) << "the whole cone lands on the GGX floor";
  expect_consistent(r);
}

TEST(Effects, ForcingAddsAndRemovesPasses) {
  json r = run_record("cornell-box", "direct,diffuse,glossy");
  EXPECT_EQ(r["parameters"]["effects"], json({"direct", "diffuse", "glossy"}));
  EXPECT_TRUE(has(r["pipelines"], "vpl_generate:diffuse+glossy"));
  EXPECT_TRUE(has(r["pipelines"], "vpl_bounds:sphere+spheroid"));
  EXPECT_EQ(r["vpls"]["slots"], 2 * 16 * 16);
  EXPECT_EQ(r["vpls"]["glossy"], 0) << "no material has a glossy lobe";

  r = run_record("glossy-ring", "diffuse");
  EXPECT_EQ(r["parameters"]["effects"], json({"diffuse"}));
  EXPECT_EQ(r["pipelines"], json({"raster", "vpl_generate:diffuse", "vpl_compact", "vpl_bounds:sphere", "vpl_floor",
                                  "interleave", "resolve"}));
  EXPECT_FALSE(has(r["passes"], "direct"));
  EXPECT_FALSE(r["times_ms"].contains("direct"));
  EXPECT_EQ(r["vpls"]["glossy"], 0);
  EXPECT_GT(r["vpls"]["diffuse"], 0);
  expect_consistent(r);

  // Direct light only: no VPL passes at all, the RSM stays as the shadow map.
  r = run_record("cornell-box", "direct");
  EXPECT_EQ(r["pipelines"], json({"raster", "interleave", "resolve", "direct_light"}));
  for (const char* pass : {"vpl_generate", "vpl_bounds"}) EXPECT_FALSE(has(r["passes"], pass)) << pass;
  EXPECT_TRUE(has(r["passes"], "rsm"));
  EXPECT_EQ(r["vpls"]["generated"], 0);
  expect_consistent(r);

  // Indirect only: no direct-light pipeline; a scene's declared effects yield to --effects.
  r = run_record("roughness-plane", "glossy");
  EXPECT_EQ(r["pipelines"], json({"raster", "vpl_generate:glossy", "vpl_compact", "vpl_bounds:sphere+spheroid",
                                  "vpl_floor", "interleave", "resolve"}));
  EXPECT_THROW(run_record("cornell-box", "direct,shiny"), Error);
}

// Images follow the effects: without direct light the direct image is black; without VPLs the
// indirect one is; and the glossy-off bounds (GLOSSY_ON = 0) equal the general ones.
TEST(Effects, ImagesAndBoundsFollowTheEffects) {
  Scene scene = load_scene("cornell-box");
  FrameSettings s = small_frame(scene, 32, 24, 16, 4);
  Effects direct_only{true, false, false}, indirect_only{false, true, false};
  Rendered a = render_checked(scene, s, "reference", {}, &direct_only);
  Rendered b = render_checked(scene, s, "reference", {}, &indirect_only);
  auto rgb_max = [](const std::vector<float>& v) {
    float m = 0;
    for (size_t i = 0; i < v.size(); ++i)
      if (i % 4 != 3) m = std::max(m, v[i]);
    return m;
  };
  EXPECT_GT(rgb_max(a.direct), 0);
  EXPECT_EQ(rgb_max(a.indirect), 0);
  EXPECT_EQ(rgb_max(b.direct), 0);
  EXPECT_GT(rgb_max(b.indirect), 0);

  Device& d = device();
  auto bounds = [&](const Effects& e) {
    Frontend f = create_frontend(d, scene, s, e);
    auto backend = create_backend(d, "reference", f.layout, backend_options({}, f.layout));
    GpuTimer timer = create_timer(d, 64);
    render_frame(d, f, *backend, timer, false);
    std::vector<gpu::VplBounds> out = read_bounds(f);
    return out;
  };
  std::vector<gpu::VplBounds> plain = bounds({true, true, false}), general = bounds({true, true, true});
  ASSERT_EQ(plain.size(), general.size());
  ASSERT_GT(plain.size(), 100u);
  for (size_t j = 0; j < plain.size(); ++j) {
    glm::vec4 p = plain[j].sphere, g = general[j].sphere;
    ASSERT_NEAR(p.w, g.w, 1e-6f * g.w) << "VPL " << j;
    ASSERT_LT(glm::length(glm::vec3(p - g)), 1e-6f * (1 + g.w)) << "VPL " << j;
    ASSERT_EQ(plain[j].axis.w, 0);
  }
}

// ---------------------------------------------------------------------------------------------
// Radiometry end to end. cornell-empty is convex: every point sees every other, so one-bounce
// indirect light with no visibility is exactly
//   L(z) = sum over walls of int kd_z/pi cos_z * E(y) kd_y/pi cos_y / max(d^2, dmin^2) dA_y,
// E(y) = I(theta_y) cos_l(y) / |y - l|^2 the spot's irradiance (no visibility either). The VPL
// sum over the GPU's VPLs (RSM 256: 65536 texels) must converge to it.

struct Wall {
  glm::dvec3 origin, u, v, n;  // y = origin + s u + t v, s, t in [0, 1]
  std::string material;
};

// The room of cornell-empty.json, written out here independently of the loader.
std::vector<Wall> room() {
  return {{{-1, -1, -1}, {2, 0, 0}, {0, 0, 2}, {0, 1, 0}, "white"},  // floor
          {{-1, 1, -1}, {2, 0, 0}, {0, 0, 2}, {0, -1, 0}, "white"},  // ceiling
          {{-1, -1, -1}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}, "white"},  // back
          {{1, -1, -1}, {0, 2, 0}, {0, 0, 2}, {-1, 0, 0}, "green"},  // x = +1
          {{-1, -1, -1}, {0, 2, 0}, {0, 0, 2}, {1, 0, 0}, "red"}};   // x = -1
}

glm::dvec3 albedo(const Scene& scene, const std::string& name) {
  for (auto& m : scene.materials)
    if (m.name == name) return glm::dvec3(m.diffuse);
  ADD_FAILURE() << name;
  return glm::dvec3(0);
}

// Midpoint rule on an N x N grid of every wall.
glm::dvec3 quadrature(const Scene& scene, glm::dvec3 z, glm::dvec3 nz, glm::dvec3 kd_z, double dmin, int n) {
  const SpotLight& l = scene.light;
  glm::dvec3 lp(l.position), ld = glm::normalize(glm::dvec3(l.direction)), intensity(l.intensity);
  double beam = glm::radians(double(l.beam_deg)), cutoff = glm::radians(double(l.cutoff_deg));
  glm::dvec3 sum(0);
  for (const Wall& w : room()) {
    glm::dvec3 kd_y = albedo(scene, w.material);
    double area = glm::length(glm::cross(w.u, w.v)) / (double(n) * n);
    glm::dvec3 wall_sum(0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        glm::dvec3 y = w.origin + (i + 0.5) / n * w.u + (j + 0.5) / n * w.v;
        glm::dvec3 to_light = lp - y;
        double r2 = glm::dot(to_light, to_light), r = std::sqrt(r2);
        double cos_l = glm::dot(w.n, to_light) / r;
        if (cos_l <= 0) continue;
        double theta = std::acos(std::clamp(glm::dot(-to_light / r, ld), -1.0, 1.0));
        double falloff = std::clamp((cutoff - theta) / (cutoff - beam), 0.0, 1.0);
        if (falloff <= 0) continue;
        glm::dvec3 dz = z - y;
        double d2 = glm::dot(dz, dz), d = std::sqrt(d2);
        double cos_y = glm::dot(w.n, dz) / d, cos_z = -glm::dot(nz, dz) / d;
        if (cos_y <= 0 || cos_z <= 0) continue;
        double g = falloff * cos_l / r2 * cos_y * cos_z / std::max(d2, dmin * dmin);
        wall_sum += g * kd_y;
      }
    sum += wall_sum * area;
  }
  return intensity * sum * kd_z / (kPi * kPi);
}

struct Probe {
  int x, y;
  glm::dvec3 p, n;
  size_t material;
};

// Pixels of a 256 x 256 image on every wall, at least MARGIN from the room's edges.
std::vector<Probe> probes(const std::vector<gpu::GSample>& samples, int width, double margin) {
  const int pixels[][2] = {{128, 128}, {128, 75},  {170, 110}, {128, 232}, {70, 225},
                           {14, 128},  {238, 140}, {128, 22},  {190, 20}};
  std::vector<Probe> out;
  for (auto& xy : pixels) {
    const gpu::GSample& g = samples[size_t(xy[1]) * width + xy[0]];
    if (!(g.pos_depth.w > 0)) continue;
    glm::dvec3 p(glm::vec3(g.pos_depth)), n(glm::vec3(g.normal_mat));
    bool inside = true;
    for (int k = 0; k < 3; ++k)
      if (std::abs(n[k]) < 0.5) inside &= std::abs(p[k]) < 1 - margin;
    if (inside) out.push_back({xy[0], xy[1], p, n, size_t(g.normal_mat.w)});
  }
  return out;
}

TEST(Radiometry, VplSumMatchesQuadratureOfOneBounce) {
  Scene scene = load_scene("cornell-empty");
  FrameSettings s = small_frame(scene, 256, 256, 256, 1);
  Frontend f = front_only(scene, s);
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  std::vector<gpu::GSample> samples = read_samples(f);
  VplCounts counts = read_counts(f);
  glm::dvec3 eye(glm::vec3(f.data.eye));
  ASSERT_GT(vpls.size(), 35000u);  // the cone in the square RSM, less what leaves by the open front
  EXPECT_EQ(counts.glossy, 0u);
  std::vector<Probe> ps = probes(samples, s.width, 0.25);
  ASSERT_GE(ps.size(), 7u) << "probes on the walls, away from the edges";
  std::map<int, int> per_wall;
  for (const Probe& p : ps) per_wall[int(glm::dot(p.n, glm::dvec3(1, 2, 3)))]++;
  EXPECT_EQ(per_wall.size(), 5u) << "a probe on every wall";
  for (const Probe& p : ps) {
    const Material& m = scene.materials[p.material];
    glm::dvec3 sum(0);
    for (auto& v : vpls)
      sum += vpl_contribution(unpack_vpl<double>(v), p.p, p.n, glm::normalize(eye - p.p), glm::dvec3(m.diffuse),
                              glm::dvec3(m.f0), std::max(double(m.alpha), SLC_ALPHA_MIN), double(s.dmin))
                 .c;
    glm::dvec3 q = quadrature(scene, p.p, p.n, glm::dvec3(m.diffuse), s.dmin, 500);
    if (getenv("SLC_VERBOSE"))
      fmt::print("probe ({}, {}) at ({:.3f}, {:.3f}, {:.3f}): VPL sum / quadrature {:.5f} {:.5f} {:.5f}\n", p.x, p.y,
                 p.p.x, p.p.y, p.p.z, sum.x / q.x, sum.y / q.y, sum.z / q.z);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(sum[c] / q[c], 1, 0.02)
          << fmt::format("pixel ({}, {}) at ({:.3f}, {:.3f}, {:.3f}) channel {}: VPL sum {:.6g}, quadrature {:.6g}",
                         p.x, p.y, p.p.x, p.p.y, p.p.z, c, sum[c], q[c]);
  }
}

// The GPU reference at a low RSM (1024 texels) is smooth in the middle of the back wall and
// already near the quadrature there. At the centre pixel the GPU equals the double-precision
// sum of the same VPLs to float error (1e-4: see test_oracle.cpp), and that sum is within 4 % of
// the quadrature: 1024 VPLs are a coarse discretization of the one-bounce integral (measured
// +1.8 / +2.2 / +3.6 % in R / G / B; 65536 texels are within 0.4 %, VplSumMatchesQuadratureOfOneBounce).
TEST(Radiometry, GpuReferenceAtLowRsmIsSmooth) {
  Scene scene = load_scene("cornell-empty");
  FrameSettings s = small_frame(scene, 256, 256, 32, 1);
  Rendered r = render_checked(scene, s, "reference");
  Frontend f = front_only(scene, s);
  std::vector<gpu::GSample> samples = read_samples(f);
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  glm::dvec3 eye(glm::vec3(f.data.eye));
  ASSERT_TRUE(all_finite(r.indirect));
  double worst = 0;
  int checked = 0;
  for (int y = 1; y < s.height - 1; ++y)
    for (int x = 1; x < s.width - 1; ++x) {
      auto at = [&](int xx, int yy) {
        return glm::dvec3(glm::make_vec3(&r.indirect[4 * (size_t(yy) * s.width + xx)]));
      };
      const gpu::GSample& g = samples[size_t(y) * s.width + x];
      if (!(g.pos_depth.w > 0) || g.normal_mat.z < 0.5) continue;  // the back wall
      if (std::abs(g.pos_depth.x) > 0.6 || std::abs(g.pos_depth.y) > 0.6) continue;
      glm::dvec3 c = at(x, y), lap = at(x - 1, y) + at(x + 1, y) + at(x, y - 1) + at(x, y + 1) - 4.0 * c;
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(lap[k]) / c[k]);
      ++checked;
    }
  EXPECT_GT(checked, 5000);
  EXPECT_LT(worst, 0.01) << "largest relative Laplacian on the back wall";
  if (getenv("SLC_VERBOSE")) fmt::print("largest relative Laplacian {:.5f} over {} pixels\n", worst, checked);

  size_t i = size_t(128) * s.width + 128;
  glm::dvec3 p(glm::vec3(samples[i].pos_depth)), n(glm::vec3(samples[i].normal_mat));
  ASSERT_GT(n.z, 0.5);
  const Material& white = scene.materials[size_t(samples[i].normal_mat.w)];
  glm::dvec3 q = quadrature(scene, p, n, glm::dvec3(white.diffuse), s.dmin, 300);
  glm::dvec3 gpu = glm::make_vec3(&r.indirect[4 * i]), sum(0);
  for (auto& v : vpls)
    sum += vpl_contribution(unpack_vpl<double>(v), p, n, glm::normalize(eye - p), glm::dvec3(white.diffuse),
                            glm::dvec3(white.f0), std::max(double(white.alpha), SLC_ALPHA_MIN), double(s.dmin))
               .c;
  if (getenv("SLC_VERBOSE"))
    fmt::print("GPU reference / VPL sum {:.6f} {:.6f} {:.6f}, VPL sum / quadrature {:.5f} {:.5f} {:.5f}\n",
               gpu.x / sum.x, gpu.y / sum.y, gpu.z / sum.z, sum.x / q.x, sum.y / q.y, sum.z / q.z);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(gpu[c] / sum[c], 1, 1e-4) << "channel " << c;
    EXPECT_NEAR(sum[c] / q[c], 1, 0.04) << "channel " << c;
  }
}

// ---------------------------------------------------------------------------------------------
// The asset scenes: skipped only where the asset folder is absent (tests/assets.h); a scene
// that fails to load fails the test.

class AssetScene : public ::testing::TestWithParam<const char*> {};

TEST_P(AssetScene, EveryBackendEqualsUnculled) {
  SLC_SKIP_WITHOUT_ASSETS();
  Scene scene = load_scene(GetParam(), test::asset_dir());
  FrameSettings s = small_frame(scene, 64, 36, 16, 4);
  Effects effects = scene_effects(scene);
  EXPECT_TRUE(effects.glossy && effects.diffuse && effects.direct);
  Rendered unculled = render_checked(scene, s, "unculled");
  EXPECT_GT(unculled.vpls.glossy, 0u);
  EXPECT_GT(unculled.vpls.diffuse, 0u);
  double lit = 0;
  for (size_t i = 0; i < unculled.indirect.size(); i += 4)
    lit += unculled.indirect[i] + unculled.indirect[i + 1] + unculled.indirect[i + 2];
  EXPECT_GT(lit, 0) << "no indirect light: the comparison checks nothing";
  for (const std::string& backend : backend_names()) {
    SCOPED_TRACE(backend);
    Rendered r = render_checked(scene, s, backend);
    EXPECT_TRUE(all_finite(r.indirect));
    EXPECT_TRUE(all_finite(r.final_image));
    EXPECT_TRUE(all_finite(r.direct));
    EXPECT_EQ(r.direct, unculled.direct);
    if (backend == "reference" || backend == "unculled") continue;
    // A culling backend reproduces the unculled estimate: the image to float error, and per
    // pixel and lobe the VPLs the exact test accepts, exactly, from no more VPLs tested.
    EXPECT_LT(relative_rmse(r.indirect, unculled.indirect), 1e-5);
    size_t mismatched = 0, over_tested = 0;
    for (auto lobe : {&CountImages::diffuse, &CountImages::glossy}) {
      const std::vector<float>&a = r.counts.*lobe, &b = unculled.counts.*lobe;
      ASSERT_EQ(a.size(), b.size());
      for (size_t p = 0; p < a.size(); p += 4) mismatched += a[p + 2] != b[p + 2], over_tested += a[p] > b[p];
    }
    EXPECT_EQ(mismatched, 0u) << "pixels whose accepted count differs from unculled";
    EXPECT_EQ(over_tested, 0u) << "pixels with more VPLs tested than unculled tests";
    EXPECT_LT(r.stats.all.vpls_per_pixel, unculled.stats.all.vpls_per_pixel) << "culls nothing";
  }
}

INSTANTIATE_TEST_SUITE_P(Assets, AssetScene, ::testing::Values("sponza", "bunny"));

}  // namespace
