// Independent CPU oracles of what the GPU shades: the exact VPL sum with glossy VPLs and glossy
// receivers, the spot's direct light (unshadowed, and shadowed where the shadow is known
// analytically), and the final image as direct plus indirect with the record's errors.
// The oracles take from the GPU only the G-buffer's positions, normals and material indices and
// the VPLs' positions, normals, kinds and flux; materials, the eye, the light and each VPL's wi
// come from the scene on the CPU, in double precision.
#include "gpu.h"
#include "images.h"
#include "reference_cache.h"
#include "run.h"
#include "slc_math.h"

#include <filesystem>
#include <fmt/core.h>
#include <unistd.h>

using namespace slc;
using namespace slc::test;

static std::string fixture(const char* name) { return std::string(SLC_SOURCE_DIR) + "/tests/data/scenes/" + name; }

static Frontend frame_with(const Scene& scene, const FrameSettings& s, const char* backend,
                           const Effects* effects = nullptr) {
  Device& d = device();
  Frontend f = create_frontend(d, scene, s, effects ? *effects : scene_effects(scene));
  auto b = create_backend(d, backend, f.layout, backend_options({}, f.layout));
  GpuTimer timer = create_timer(d, 64);
  render_frame(d, f, *b, timer, false);
  return f;
}

// Shading-layout index of screen pixel (x, y) (shaders/common.glsl shading_index).
static size_t shading_index(const Frontend& f, int x, int y) {
  const glm::uvec4 l = f.data.shading;
  int n = f.settings.interleave;
  return size_t((y % n) * l.w + y / n) * l.x + (x % n) * l.z + x / n;
}

// Per-pixel agreement of a GPU image with its oracle: |gpu - cpu| <= tol (|cpu| + floor) per
// channel, FLOOR a small share of the image's mean so that pixels near black are held to an
// absolute bound (their relative error carries no information).
struct Agreement {
  size_t pixels = 0, bad = 0;
  double worst = 0;  // max |gpu - cpu| / (|cpu| + floor)
  void add(glm::dvec3 gpu, glm::dvec3 cpu, double floor, double tol) {
    ++pixels;
    double e = 0;
    for (int c = 0; c < 3; ++c) e = std::max(e, std::abs(gpu[c] - cpu[c]) / (std::abs(cpu[c]) + floor));
    worst = std::max(worst, e);
    bad += !(e <= tol);
  }
};

static const Material& material_of(const Scene& scene, const gpu::GSample& g) {
  return scene.materials.at(size_t(g.normal_mat.w));
}

// A glossy VPL's alpha and F0 are those of a material of the scene with a glossy lobe.
static bool glossy_material_of_scene(const Scene& scene, const gpu::Vpl& v) {
  for (const Material& m : scene.materials)
    if (std::max(m.f0.x, std::max(m.f0.y, m.f0.z)) > 0 && glm::vec3(v.f0) == m.f0 &&
        v.normal.w == std::max(m.alpha, float(SLC_ALPHA_MIN)))
      return true;
  return false;
}

// The exact VPL sum, per pixel, against the GPU reference at interleave 1. Float error: each
// term is a product of ~30 float operations on the same float inputs (a few ulps, 1e-6
// relative), except D near a narrow lobe's peak, where the float half vector's angular error
// (~1e-7 rad) becomes a relative error of ~4 theta dtheta / alpha^2 < 1e-5 for alpha >= 0.05;
// the float sum of M positive terms adds at most (M - 1) 2^-24 relative: 2e-4 for M = 3200
// VPLs, and about sqrt(M) 2^-24 = 4e-6 in practice. The tolerance 1e-3 holds that worst case
// with a 5x margin; the bugs it must catch (a flipped view vector, alpha and F0 swapped) move
// glossy pixels by far more than that.
struct GlossyCase {
  const char* scene;
  float alpha;  // 0: the scene's own
};
static void PrintTo(const GlossyCase& c, std::ostream* os) { *os << c.scene << " alpha " << c.alpha; }
class GlossyOracle : public ::testing::TestWithParam<GlossyCase> {};

TEST_P(GlossyOracle, ReferenceMatchesCpuOracle) {
  Scene scene = load_scene(GetParam().scene);
  if (GetParam().alpha > 0)
    for (Material& m : scene.materials)
      if (std::max(m.f0.x, std::max(m.f0.y, m.f0.z)) > 0) m.alpha = GetParam().alpha;
  FrameSettings s = small_frame(scene, 64, 36, 64, 1);  // 64^2 texels: up to 8192 VPLs
  Frontend f = frame_with(scene, s, "reference");
  std::vector<gpu::Vpl> vpls = read_vpls(f);
  std::vector<gpu::GSample> samples = read_samples(f);
  std::vector<glm::vec4> shading = read_shading(f);

  glm::dvec3 eye(scene.camera.origin), light(scene.light.position);
  std::vector<VplT<double>> cpu_vpls;
  size_t glossy = 0, foreign = 0;
  for (const gpu::Vpl& g : vpls) {
    VplT<double> v = unpack_vpl<double>(g);
    v.wi = glm::normalize(light - v.pos), v.cos_i = glm::dot(v.normal, v.wi);
    if (v.kind == SLC_KIND_GLOSSY) ++glossy, foreign += !glossy_material_of_scene(scene, g);
    cpu_vpls.push_back(v);
  }
  ASSERT_GT(glossy, 500u) << "the scene must make many glossy VPLs";
  EXPECT_EQ(foreign, 0u) << "glossy VPLs whose alpha and F0 are no glossy material's of the scene";

  std::vector<glm::dvec3> expected(samples.size());
  double mean = 0;
  size_t covered = 0, glossy_receivers = 0;
  for (size_t i = 0; i < samples.size(); ++i) {
    const gpu::GSample& g = samples[i];
    if (!(g.pos_depth.w > 0)) continue;
    const Material& m = material_of(scene, g);
    glm::dvec3 p(glm::vec3(g.pos_depth)), n(glm::vec3(g.normal_mat)), sum(0);
    for (const VplT<double>& v : cpu_vpls)
      sum += vpl_contribution(v, p, n, glm::normalize(eye - p), glm::dvec3(m.diffuse), glm::dvec3(m.f0),
                              std::max(double(m.alpha), SLC_ALPHA_MIN), double(s.dmin))
                 .c;
    expected[i] = sum, mean += (sum.x + sum.y + sum.z) / 3, ++covered;
    glossy_receivers += std::max(m.f0.x, std::max(m.f0.y, m.f0.z)) > 0 && sum.x > 0;
  }
  ASSERT_GT(covered, 0u);
  mean /= double(covered);
  ASSERT_GT(mean, 0);
  Agreement a;
  for (size_t i = 0; i < samples.size(); ++i)
    if (samples[i].pos_depth.w > 0) a.add(glm::dvec3(glm::vec3(shading[i])), expected[i], 1e-3 * mean, 1e-3);
  if (std::string(GetParam().scene) == "glossy-ring") {
    EXPECT_GT(glossy_receivers, 100u) << "lit glossy receivers";
  }
  EXPECT_EQ(a.bad, 0u) << a.bad << " of " << a.pixels << " pixels off the oracle by more than 1e-3; worst " << a.worst;
  std::printf("[ %s alpha %g ] %zu VPLs (%zu glossy), %zu pixels (%zu lit glossy receivers): worst %.2g\n",
              GetParam().scene, GetParam().alpha, vpls.size(), glossy, a.pixels, glossy_receivers, a.worst);
}

INSTANTIATE_TEST_SUITE_P(Oracle, GlossyOracle,
                         ::testing::Values(GlossyCase{"glossy-ring", 0}, GlossyCase{"roughness-plane", 0},
                                           GlossyCase{"roughness-plane", 0.05f}),
                         [](const auto& info) {
                           std::string name = info.param.scene;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name + (info.param.alpha > 0 ? "_alpha005" : "");
                         });

// Falloff of the spot at angle THETA from its axis (slc_math.h spot_falloff, from the angle).
static double falloff_at(const SpotLight& l, double theta) {
  double beam = glm::radians(double(l.beam_deg)), cutoff = glm::radians(double(l.cutoff_deg));
  return std::clamp((cutoff - theta) / (cutoff - beam), 0.0, 1.0);
}

// The spot's direct light at P (normal N, material M), unshadowed: the receiver's BRDF times
// cos towards the light times I falloff / d^2 (d^2 clamped at dmin^2, as for VPLs). The falloff
// takes the angle from the axis, acos of a cosine, which a Vulkan device may compute with an
// error of 4096 ulps (the spec's precision of atan, which asin and acos inherit): 2.4e-4 rad at
// 0.5 to 1 rad, and lavapipe is off by ~1e-5 rad. So the oracle gives the interval [LO, HI] of
// the falloff over theta +- that error; away from the ramp (inside the beam) it is one value.
struct DirectOracle {
  glm::dvec3 lo, hi;
};
static DirectOracle direct_oracle(const Scene& scene, double dmin, glm::dvec3 p, glm::dvec3 n, const Material& m) {
  const SpotLight& l = scene.light;
  glm::dvec3 to_light = glm::dvec3(l.position) - p;
  double dist = glm::length(to_light);
  glm::dvec3 wl = to_light / dist;
  double theta = std::acos(std::clamp(glm::dot(-wl, glm::dvec3(l.direction)), -1.0, 1.0));
  double acos_error = 4096 * std::ldexp(1.0, std::ilogb(std::max(theta, 1e-30)) - 23);
  glm::dvec3 wv = glm::normalize(glm::dvec3(scene.camera.origin) - p);
  glm::dvec3 base =
      surface_f_cos(n, wl, wv, glm::dvec3(m.diffuse), glm::dvec3(m.f0), std::max(double(m.alpha), SLC_ALPHA_MIN)) *
      glm::dvec3(l.intensity) / std::max(dist * dist, dmin * dmin);
  return {base * falloff_at(l, theta + acos_error), base * falloff_at(l, theta - acos_error)};
}

// Per-pixel agreement with an interval: GPU within [lo (1 - tol) - floor, hi (1 + tol) + floor].
struct IntervalAgreement {
  size_t pixels = 0, bad = 0;
  void add(glm::dvec3 gpu, const DirectOracle& o, double floor, double tol) {
    ++pixels;
    bool ok = true;
    for (int c = 0; c < 3; ++c)
      ok = ok && gpu[c] >= o.lo[c] * (1 - tol) - floor && gpu[c] <= o.hi[c] * (1 + tol) + floor;
    bad += !ok;
  }
};

// Direct light in a scene with no shadow (roughness-plane: a floor and a wall, the light in
// front of both; its metal floor puts the spot's glossy highlight in view) and in shadow-square
// (a square 0.5 m above a two-lobe floor, the spot 2 m up beside it): there a floor point is in
// shadow iff its ray to the light crosses the square, which is computed exactly. Points whose
// ray passes within 2 RSM texels of the square's edge are left out (the shadow map resolves the
// edge only to a texel). Float error: one product of ~40 float operations per pixel, a few
// ulps (1e-6 relative), and the falloff's interval above. The tolerance 1e-4 holds it with a
// large margin and catches a light 5 % too bright (or 0.1 %) wherever the falloff is 1.
TEST(Oracle, DirectLightMatchesCpuOracle) {
  for (const char* name : {"roughness-plane", "shadow-square"}) {
    bool square = std::string(name) == "shadow-square";
    Scene scene = load_scene(square ? fixture("shadow-square.json") : std::string(name));
    FrameSettings s = small_frame(scene, 128, 96, 64, 1);
    Effects direct_only{true, false, false};
    Frontend f = frame_with(scene, s, "reference", &direct_only);
    std::vector<gpu::GSample> samples = read_samples(f);
    std::vector<glm::vec4> direct(static_cast<const glm::vec4*>(f.direct.data),
                                  static_cast<const glm::vec4*>(f.direct.data) + size_t(s.width) * s.height);
    std::vector<size_t> index;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) index.push_back(shading_index(f, x, y));

    // shadow-square: the occluder is horizontal at height H, [-half, half]^2.
    const double h = 0.5, half = 0.3;
    glm::dvec3 light(scene.light.position);
    double texel = (light.y - h) * 2 * std::tan(glm::radians(double(scene.light.cutoff_deg))) / s.rsm;
    std::vector<DirectOracle> expected(direct.size());
    std::vector<int> kind(direct.size(), 0);  // 0 no geometry or left out, 1 lit, 2 in shadow
    double mean = 0;
    size_t full_beam = 0;
    for (size_t p = 0; p < direct.size(); ++p) {
      const gpu::GSample& g = samples[index[p]];
      if (!(g.pos_depth.w > 0)) continue;
      glm::dvec3 q(glm::vec3(g.pos_depth)), n(glm::vec3(g.normal_mat));
      expected[p] = direct_oracle(scene, s.dmin, q, n, material_of(scene, g));
      kind[p] = 1;
      if (square && q.y < h) {  // a floor point: where does its ray to the light cross the square's plane?
        glm::dvec3 x = q + (light - q) * ((h - q.y) / (light.y - q.y));
        double inside = half - std::max(std::abs(x.x), std::abs(x.z));  // > 0: inside the square
        if (std::abs(inside) < 2 * texel)
          kind[p] = 0;
        else if (inside > 0)
          kind[p] = 2, expected[p] = {glm::dvec3(0), glm::dvec3(0)};
      }
      if (kind[p] == 1) {
        mean += (expected[p].hi.x + expected[p].hi.y + expected[p].hi.z) / 3;
        full_beam += expected[p].lo == expected[p].hi && expected[p].hi.x > 0;
      }
    }
    mean /= double(std::count(kind.begin(), kind.end(), 1));
    IntervalAgreement lit, shadow;
    for (size_t p = 0; p < direct.size(); ++p) {
      if (kind[p] == 0) continue;
      (kind[p] == 1 ? lit : shadow).add(glm::dvec3(glm::vec3(direct[p])), expected[p], 1e-4 * mean, 1e-4);
    }
    EXPECT_GT(full_beam, 100u) << name << ": lit pixels in the spot's full beam";
    EXPECT_EQ(lit.bad, 0u) << name << ": " << lit.bad << " of " << lit.pixels << " lit pixels off the oracle";
    if (square) {
      EXPECT_GT(shadow.pixels, 50u) << "pixels in the square's shadow";
      EXPECT_EQ(shadow.bad, 0u) << shadow.bad << " of " << shadow.pixels << " pixels in shadow are lit";
    }
    std::printf("[ %s ] lit %zu pixels (%zu in the full beam), in shadow %zu pixels\n", name, lit.pixels, full_beam,
                shadow.pixels);
  }
}
