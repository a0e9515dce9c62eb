// Beckmann lobes on the device: the GLSL equal to C++ (shaders/tests/beckmann_mirror.comp), the VPL
// sum against an independent quadrature of one bounce, every culling backend equal to unculled, and
// the K-seed mean converging to the exact Beckmann sum. test_beckmann.cpp tests the lobes on the
// CPU.
#include "frontend.h"
#include "gpu.h"
#include "metrics.h"
#include "rng.h"
#include "slc_math.h"
#include "textbook.h"

#include <cstdio>
#include <fmt/core.h>
#include <memory>

namespace {

using namespace slc;
using namespace slc::test;
using glm::dvec3;
using glm::vec3;
using glm::vec4;

// ---------------------------------------------------------------------------------------------
// GLSL equals C++ (shaders/tests/beckmann_mirror.comp), as tests/test_glsl_mirror.cpp does for the rest.

struct BeckmannIn {
  gpu::Vpl vpl;
  vec4 p, n, wv, kd, f0, scalars, more;  // as in beckmann_mirror.comp
};
struct BeckmannOut {
  vec4 o[7];
};

template <class T>
BeckmannOut evaluate(const BeckmannIn& m) {
  using V = vec3t<T>;
  VplT<T> v = unpack_vpl<T>(m.vpl);
  T cos_a = m.scalars.x, cos_b = m.scalars.y, sin2 = m.scalars.z, alpha = m.scalars.w, cos_h = m.more.x;
  int ndf = int(m.more.y), ndf_r = int(m.wv.w);
  T xi = m.f0.w, delta = m.kd.w, dmin = m.p.w;
  V p(vec3(m.p)), n(vec3(m.n)), wv(vec3(m.wv)), kd(vec3(m.kd)), f0(vec3(m.f0));
  auto out = [](V a, T w) { return vec4(vec3(a), float(w)); };
  BeckmannOut r{};
  r.o[0] = vec4(float(beckmann_d_sin2(sin2, alpha)), float(beckmann_cos_lambda(cos_a, alpha)),
                float(beckmann_f_cos_sin2(cos_a, cos_b, sin2, alpha)),
                float(microfacet_f_cos(SLC_NDF_BECKMANN, cos_a, cos_b, cos_h, alpha)));
  V dv = p - v.pos;
  V w = glm::dot(dv, dv) > T(0) ? glm::normalize(dv) : v.normal;
  r.o[1] = out(vpl_intensity(v, w), microfacet_f_cos_sin2(ndf, cos_a, cos_b, sin2, alpha));
  r.o[2] = out(lobe_intensity(v, w, SLC_NDF_GGX), microfacet_f_cos(ndf, cos_a, cos_b, cos_h, alpha));
  Contribution<T> c = vpl_contribution(v, p, n, wv, kd, f0, T(m.n.w), dmin, ndf_r);
  r.o[3] = out(surface_f_cos(n, -w, wv, kd, f0, T(m.n.w), ndf_r), c.d2);
  r.o[4] = out(c.c, c.ibar);
  bool ok;
  V estimate = rr_estimate(c, xi, delta, false, ok);
  r.o[5] = out(estimate, T(ok));
  r.o[6] = vec4(float(blinn_phong_d_sin2(sin2, alpha)), float(blinn_phong_f_cos_sin2(cos_a, cos_b, sin2, alpha)),
                float(log_one_minus(sin2)), float(microfacet_f_cos(SLC_NDF_BLINN_PHONG, cos_a, cos_b, cos_h, alpha)));
  return r;
}

// sin^2 of the half vector of unit A and B about N.
double half_sin2(dvec3 a, dvec3 b, dvec3 n) {
  dvec3 h = glm::normalize(a + b);
  return glm::dot(glm::cross(n, h), glm::cross(n, h));
}
// Allowance (relative) of a value that takes exp(-x): Vulkan's exp is exact to 3 + 2 |x| ulps,
// and x carries the few ulps of its own float division: (3 + 6 x) ulps, x = tan^2 / alpha^2 at
// most (Beckmann's; Blinn-Phong's is smaller), x <= 104 (beyond, exp is 0 in float). Blinn-Phong
// adds log's absolute error, 2^-21 on [0.5, 2] (where s >= 1e-2 takes log(1 - s)), times n / 2.
// Both add the float rounding of s = sin^2 itself (2 ulps of 1, 2^-22) through d ln D / ds,
// which grows as 1 - s -> 0: Beckmann 1 / ((1 - s)^2 a^2) + 2 / (1 - s), Blinn-Phong (n/2) / (1 - s).
double exp_allowance(double sin2, double alpha, int ndf) {
  if (ndf == SLC_NDF_GGX) return 0;
  double a2 = alpha * alpha, n_half = 1 / a2 - 1;
  double x = std::min(sin2 / (std::max(1 - sin2, 1e-3) * a2), 104.0);
  double log_error = ndf == SLC_NDF_BLINN_PHONG && sin2 >= 1e-2 ? std::min(1 / a2, 104 / sin2) : 0;
  double c2 = std::max(1 - sin2, 1e-3), c2_bp = std::max(1 - sin2, 1e-30);
  double ds = ndf == SLC_NDF_BLINN_PHONG ? n_half / c2_bp : 1 / (c2 * c2 * a2) + 2 / c2;
  return (3 + 6 * x) * 0x1.0p-23 + log_error * 0x1.0p-21 + ds * 0x1.0p-22;
}

TEST(Beckmann, GlslEqualsCpp) {
  SplitMix r(1957);
  std::vector<BeckmannIn> in;
  std::vector<dvec3> allowances;  // exp_allowance of the VPL's and the receiver's values
  for (int i = 0; i < 6000; ++i) {
    BeckmannIn m{};
    double s = r.pick({1e-3, 1.0, 1e3});
    double alpha = r.pick({1e-4, 1e-3, 0.1, 0.5, 1.0}), cos_i = r.pick({1e-6, 0.5, 1.0, r.u()});
    dvec3 q = s * dvec3(2 * r.u() - 1, 2 * r.u() - 1, 2 * r.u() - 1), nq = r.unit(), wi = around(nq, cos_i, r);
    int kind = r.u() < 0.9 ? SLC_KIND_GLOSSY : SLC_KIND_DIFFUSE;
    int ndf = r.pick({SLC_NDF_BECKMANN, SLC_NDF_BECKMANN, SLC_NDF_BLINN_PHONG, SLC_NDF_BLINN_PHONG, SLC_NDF_GGX});
    m.vpl.pos = vec4(vec3(q), float(kind));
    m.vpl.normal = vec4(vec3(nq), float(alpha));
    m.vpl.wi = vec4(vec3(wi), float(cos_i));
    m.vpl.flux = vec4(float(r.log_range(1e-4, 1)), float(r.log_range(1e-4, 1)), float(r.log_range(1e-4, 1)), 0);
    m.vpl.f0 = vec4(float(r.u()), float(r.u()), float(r.u()), kind == SLC_KIND_GLOSSY ? float(ndf) : 0.f);
    dvec3 wr = glm::dvec3(mirror_dir(vec3(wi), vec3(nq)));
    dvec3 u = r.u() < 0.5 ? around(nq, r.u(), r) : glm::normalize(wr + alpha * r.log_range(1e-2, 10) * r.unit());
    if (r.u() < 0.1) u = around(nq, 1e-5, r);  // grazing exitance
    dvec3 p = q + s * r.log_range(1e-3, 3) * u;
    dvec3 nz = around(-u, r.u(), r), wv = around(nz, r.u(), r);
    double alpha_r = r.pick({1e-4, 1e-3, 0.1, 1.0});
    int ndf_r = r.pick({SLC_NDF_BECKMANN, SLC_NDF_BLINN_PHONG, SLC_NDF_GGX});
    m.p = vec4(vec3(p), float(0.01 * s));
    m.n = vec4(vec3(nz), float(alpha_r));
    m.wv = vec4(vec3(wv), float(ndf_r));
    m.kd = vec4(float(r.u()), float(r.u()), float(r.u()), float(r.pick({5e-4, 5e-3, 5e-2}) / (s * s)));
    m.f0 = vec4(float(r.u()), float(r.u()), float(r.u()), float(r.u() < 0.1 ? 1.0 : r.log_range(0x1.0p-24, 1)));
    double a = r.pick({1e-4, 1e-3, 0.1, 0.5, 1.0});
    double ca = r.pick({1e-6, 1e-3, r.u(), 1.0}), cb = r.pick({1e-6, 1e-3, r.u(), 1.0});
    double sin2 = std::min(1.0, r.pick({0.0, 1e-9, a * a * r.u(), a * a * 10 * r.u(), r.u(), 1.0}));
    m.scalars = vec4(float(ca), float(cb), float(sin2), float(a));
    m.more =
        vec4(float(std::sqrt(1 - sin2)), float(r.pick({SLC_NDF_BECKMANN, SLC_NDF_BLINN_PHONG, SLC_NDF_GGX})), 0, 0);
    in.push_back(m);
    dvec3 w = glm::normalize(p - q);
    // The scalar functions take the same float s on both sides: exp and log only.
    double xs = std::min(double(m.scalars.z) / (std::max(1.0 - m.scalars.z, 1e-3) * a * a), 104.0);
    double as = (3 + 6 * xs) * 0x1.0p-23 +
                (m.scalars.z >= 1e-2 ? std::min(1 / (a * a), 104 / double(m.scalars.z)) : 0) * 0x1.0p-21;
    double av = exp_allowance(half_sin2(wi, w, nq), std::max(alpha, SLC_ALPHA_MIN), ndf);
    double ar = exp_allowance(half_sin2(-w, wv, nz), alpha_r, ndf_r);
    allowances.push_back(dvec3(as, av, ar));
  }
  std::vector<BeckmannOut> gpu_out = run_mirror<BeckmannOut>("beckmann_mirror.comp", in);
  ASSERT_EQ(gpu_out.size(), in.size());
  size_t failures = 0, compared = 0, decisions = 0;
  double worst = 0;
  SplitMix jitter(5);
  for (size_t i = 0; i < in.size(); ++i) {
    BeckmannOut c = evaluate<float>(in[i]), g = gpu_out[i], base = evaluate<double>(in[i]);
    // Conditioning, as in test_glsl_mirror.cpp: how far the double outputs move when the unit
    // vectors and the receiver position carry 8 ulps of error.
    BeckmannOut tol{};
    for (int k = 0; k < 4; ++k) {
      BeckmannIn q = in[i];
      float d = glm::length(vec3(q.p) - vec3(q.vpl.pos));
      auto shake = [&](vec4& v, float size) {
        for (int l = 0; l < 3; ++l) v[l] += float(size * 0x1.0p-20 * (2 * jitter.u() - 1));
      };
      shake(q.vpl.normal, 1), shake(q.vpl.wi, 1), shake(q.n, 1), shake(q.wv, 1), shake(q.p, d);
      BeckmannOut o = evaluate<double>(q);
      for (int row = 1; row < 7; ++row)
        for (int l = 0; l < 4; ++l) tol.o[row][l] = std::max(tol.o[row][l], std::abs(o.o[row][l] - base.o[row][l]));
    }
    bool ok = c.o[5].w == g.o[5].w;
    if (!ok) {  // the RR decision may differ only within float slack of its boundary
      double ibar = c.o[4].w, d2 = c.o[3].w;
      double margin = std::max(1e-5 * ibar, 2.0 * tol.o[4].w);
      if (std::abs(double(in[i].f0.w) * in[i].kd.w * d2 - ibar) <= margin)
        ++decisions;
      else if (++failures <= 20)
        ADD_FAILURE() << "input " << i << ": rr decision differs";
    }
    for (int row = 0; row < 7; ++row) {
      double vmax = 0;
      for (int l = 0; l < 3; ++l) vmax = std::max({vmax, std::abs(double(g.o[row][l])), std::abs(double(c.o[row][l]))});
      for (int l = 0; l < 4; ++l) {
        // The allowance of the exp (and log) that the value depends on.
        dvec3 x = allowances[i];
        double exp_ulps = row == 0 || row == 6 || l == 3 ? x.x : row < 3 ? x.y : row == 3 ? x.z : std::max(x.y, x.z);
        if (row == 3 && l == 3) exp_ulps = 0;  // d2
        if (row == 5 && (l == 3 || !ok)) continue;
        float a = g.o[row][l], b = c.o[row][l];
        if (!std::isfinite(a) || !std::isfinite(b)) {
          if (++failures <= 20) ADD_FAILURE() << "input " << i << " out " << row << "." << l << " not finite";
          continue;
        }
        bool rgb = row > 0 && row < 6 && l < 3;
        // Floor 1e-24: exp(-x) near float's smallest normal meets products that the GPU flushes
        // to zero as denormals; no value of a scene comes near it.
        double scale = std::max({std::abs(double(a)), std::abs(double(b)), rgb ? 1e-6 * vmax : 0.0, 1e-24});
        double allowed = (1e-5 + exp_ulps) * scale + 2 * tol.o[row][l];
        double diff = std::abs(double(a) - double(b));
        ++compared;
        worst = std::max(worst, diff / scale);
        if (diff > allowed && ++failures <= 20)
          ADD_FAILURE() << fmt::format("input {} out {}.{}: glsl {:.9g} c++ {:.9g}, rel {:.3g}, allowed {:.3g}", i, row,
                                       l, a, b, diff / scale, allowed / scale);
      }
    }
  }
  std::printf("[beckmann] mirror: %zu inputs, %zu values, max rel diff %.3g, %zu RR decisions at the boundary\n",
              in.size(), compared, worst, decisions);
  EXPECT_EQ(failures, 0u);
}

// ---------------------------------------------------------------------------------------------
// One bounce against an independent quadrature. roughness-plane: a spot over a glossy floor
// (y = 0), a diffuse back wall (z = -2). No visibility (as the VPL sum): the light reflected
// once by the floor onto a wall point z is, over the spot's directions w (solid angle),
//   L(z) = kd/pi int I(w) f(wi, wo) cos_o cos_z / d^2 dw,
// y the floor point w hits, wi towards the light, wo = (z - y)/d, f Fresnel-Schlick times the
// textbook microfacet BRDF D G2 / (4 cos_i cos_o). Midpoint rule in (theta, phi) about the axis.

using Brdf = double (*)(double cos_i, double cos_o, double cos_h, double alpha);
double textbook_beckmann(double cos_i, double cos_o, double cos_h, double alpha) {
  double g2 = 1 / (1 + textbook_lambda(cos_i, alpha) + textbook_lambda(cos_o, alpha));
  return textbook_d(cos_h, alpha) * g2 / (4 * cos_i * cos_o);
}
double textbook_blinn_phong(double cos_i, double cos_o, double cos_h, double alpha) {
  double g2 = 1 / (1 + textbook_lambda(cos_i, alpha) + textbook_lambda(cos_o, alpha));
  return textbook_blinn_phong_d(cos_h, alpha) * g2 / (4 * cos_i * cos_o);
}
double textbook_ggx(double cos_i, double cos_o, double cos_h, double alpha) {
  auto lambda = [&](double c) { return (-1 + std::sqrt(1 + alpha * alpha * (1 - c * c) / (c * c))) / 2; };
  double c2 = cos_h * cos_h, k = c2 * (alpha * alpha - 1) + 1;
  double d = alpha * alpha / (kPi * k * k);
  return d / (1 + lambda(cos_i) + lambda(cos_o)) / (4 * cos_i * cos_o);
}

dvec3 one_bounce(const Scene& scene, dvec3 z, dvec3 nz, dvec3 kd_z, Brdf brdf, int n) {
  const SpotLight& l = scene.light;
  const Material& floor = scene.materials.at(0);
  dvec3 lp(l.position), axis = glm::normalize(dvec3(l.direction)), f0(floor.f0), t1, t2;
  orthonormal_basis(axis, t1, t2);
  double beam = glm::radians(double(l.beam_deg)), cutoff = glm::radians(double(l.cutoff_deg));
  dvec3 sum(0);
  for (int i = 0; i < n; ++i) {
    double theta = (i + 0.5) * cutoff / n;
    double falloff = std::clamp((cutoff - theta) / (cutoff - beam), 0.0, 1.0);
    for (int j = 0; j < 2 * n; ++j) {
      double phi = (j + 0.5) * kPi / n;
      dvec3 w = std::cos(theta) * axis + std::sin(theta) * (std::cos(phi) * t1 + std::sin(phi) * t2);
      double t = -lp.y / w.y;  // the floor y = 0
      dvec3 y = lp + t * w, wi = -w, dz = z - y;
      double d2 = glm::dot(dz, dz);
      dvec3 wo = dz / std::sqrt(d2), h = glm::normalize(wi + wo);
      double cos_z = -glm::dot(nz, wo);
      if (wo.y <= 0 || cos_z <= 0) continue;
      dvec3 fresnel = f0 + (1.0 - f0) * std::pow(1 - glm::dot(wi, h), 5);
      double g = falloff * brdf(wi.y, wo.y, h.y, double(floor.alpha)) * wo.y * cos_z / std::max(d2, 1e-4);
      sum += fresnel * g * std::sin(theta);
    }
  }
  double dw = (cutoff / n) * (kPi / n);
  return dvec3(l.intensity) * sum * dw * kd_z / kPi;
}

TEST(Beckmann, OneBounceMatchesQuadrature) {
  for (const char* name : {"roughness-plane-beckmann", "roughness-plane", "blinn-phong"}) {
    Scene scene = load_scene(std::string(name) == "blinn-phong" ? "roughness-plane-beckmann" : name);
    ASSERT_EQ(scene.materials.at(0).name, "metal");
    if (std::string(name) == "blinn-phong") scene.materials[0].ndf = SLC_NDF_BLINN_PHONG;
    int ndf = scene.materials[0].ndf;
    Brdf brdf = ndf == SLC_NDF_BECKMANN      ? textbook_beckmann
                : ndf == SLC_NDF_BLINN_PHONG ? textbook_blinn_phong
                                             : textbook_ggx;
    FrameSettings s = small_frame(scene, 32, 18, 256, 1);
    Frontend f = front_only(scene, s);
    std::vector<gpu::Vpl> vpls = read_vpls(f);
    ASSERT_GT(vpls.size(), 40000u) << name;
    dvec3 eye(scene.camera.origin), nz(0, 0, 1), kd(scene.materials.at(1).diffuse);
    // On the wall: the spot's mirror image (y ~ 1), around it, and out in the tails.
    for (dvec3 z : {dvec3(0, 1, -2), dvec3(0, 0.5, -2), dvec3(0, 1.6, -2), dvec3(0.8, 1, -2), dvec3(-1.5, 0.6, -2),
                    dvec3(0, 2.6, -2), dvec3(2.5, 2, -2)}) {
      dvec3 sum(0);
      for (const gpu::Vpl& v : vpls)
        sum +=
            vpl_contribution(unpack_vpl<double>(v), z, nz, glm::normalize(eye - z), kd, dvec3(0), 1.0, double(s.dmin))
                .c;
      dvec3 q = one_bounce(scene, z, nz, kd, brdf, 600);
      std::printf("[beckmann] %s at (%.1f, %.1f, %.1f): VPL sum %.5g, quadrature %.5g, ratio %.4f\n", name, z.x, z.y,
                  z.z, sum.x, q.x, sum.x / q.x);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c] / q[c], 1, 0.01) << name << " channel " << c;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Every culling backend gives the unculled image of a Beckmann scene: the same accepted VPLs at
// every pixel, the same image up to the order of float sums; and the hard alphas stay finite.

void expect_backends_equal(const Scene& scene, const FrameSettings& s, const std::string& what, bool reference) {
  SCOPED_TRACE(what);
  Rendered unculled = render_checked(scene, s, "unculled");
  ASSERT_TRUE(all_finite(unculled.indirect));
  ASSERT_TRUE(all_finite(unculled.final_image));
  double accepted = 0;
  for (size_t p = 2; p < unculled.counts.glossy.size(); p += 4) accepted += unculled.counts.glossy[p];
  EXPECT_GT(accepted, 0) << "no glossy VPL accepted anywhere: the case checks nothing";
  if (reference) {
    Rendered r = render_checked(scene, s, "reference");
    EXPECT_TRUE(all_finite(r.indirect) && all_finite(r.final_image)) << "reference";
  }
  for (const char* backend : {"tiled", "splatting", "clustered"}) {
    Rendered r = render_checked(scene, s, backend);
    EXPECT_TRUE(all_finite(r.indirect)) << backend;
    EXPECT_TRUE(all_finite(r.final_image)) << backend;
    EXPECT_LT(relative_rmse(r.indirect, unculled.indirect), 1e-5) << backend;
    size_t differ = 0;
    for (auto lobe : {&CountImages::diffuse, &CountImages::glossy}) {
      const std::vector<float>&a = r.counts.*lobe, &b = unculled.counts.*lobe;
      ASSERT_EQ(a.size(), b.size());
      for (size_t p = 2; p < a.size(); p += 4) differ += a[p] != b[p];
    }
    EXPECT_EQ(differ, 0u) << backend << ": pixels whose accepted count differs from unculled";
  }
}

Scene with_alpha(Scene scene, float alpha) {
  for (auto& m : scene.materials)
    if (std::max({m.f0.x, m.f0.y, m.f0.z}) > 0) m.alpha = alpha;
  return scene;
}

TEST(Beckmann, CullingBackendsEqualUnculled) {
  // Interleaved and not, spheroids and spheres, and the hard alphas (finite on every backend).
  struct Case {
    float alpha;
    int n;
    bool sphere;
  };
  Scene plane = load_scene("roughness-plane-beckmann");
  for (Case c : {Case{0.2f, 8, false}, Case{0.2f, 1, true}, Case{1e-3f, 8, false}, Case{1.f, 1, false}}) {
    FrameSettings s = small_frame(plane, 70, 46, 24, c.n);  // not a multiple of 8: partial sub-images
    s.bounds = c.sphere ? SLC_BOUNDS_SPHERE : SLC_BOUNDS_ELLIPSOID;
    expect_backends_equal(
        with_alpha(plane, c.alpha), s,
        fmt::format("roughness-plane-beckmann alpha {} N={} {}", c.alpha, c.n, c.sphere ? "sphere" : "ellipsoid"),
        c.alpha != 0.2f);
  }
  // Blinn-Phong, at its alpha 1 (D = 1 / pi) too.
  for (float alpha : {0.2f, 1.f}) {
    Scene phong = with_alpha(plane, alpha);
    phong.materials.at(0).ndf = SLC_NDF_BLINN_PHONG;
    expect_backends_equal(phong, small_frame(plane, 70, 46, 24, 8), fmt::format("Blinn-Phong floor, alpha {}", alpha),
                          alpha == 1.f);
  }
  // Beckmann and Blinn-Phong receivers too: the gold ring (and its light on itself).
  for (int ndf : {SLC_NDF_BECKMANN, SLC_NDF_BLINN_PHONG}) {
    Scene ring = load_scene("glossy-ring");
    for (auto& m : ring.materials) m.ndf = ndf;
    expect_backends_equal(ring, small_frame(ring, 70, 46, 24, 8), fmt::format("glossy-ring, NDF {}", ndf), false);
  }
}

// ---------------------------------------------------------------------------------------------
// Unbiased through the fit: the mean of K seeds converges to the exact Beckmann VPL sum like
// K^-1/2 (as Core.StochasticMeanConvergesToReference for the diffuse Cornell box).

struct Convergence {
  std::vector<double> k, rmse, bias;
  double frame_bias_std = 0, frame_rel_mse = 0, frame_mse = 0;  // of one frame, averaged over the K frames
  VplStats stats;
};

Convergence converge(const Scene& scene, const FrameSettings& settings, uint32_t k_max) {
  Device& d = device();
  uint32_t before = *d.validation_messages;
  std::vector<float> ref;
  {
    Frontend f = create_frontend(d, scene, settings, scene_effects(scene));
    auto reference = create_backend(d, "reference", f.layout, backend_options({}, f.layout));
    GpuTimer timer = create_timer(d, 64);
    render_frame(d, f, *reference, timer, false);
    const float* p = static_cast<const float*>(f.indirect.data);
    ref.assign(p, p + size_t(settings.width) * settings.height * 4);
    reference.reset();
  }
  Frontend f = create_frontend(d, scene, settings, scene_effects(scene));
  auto backend =
      create_backend(d, "unculled", f.layout, backend_options({}, f.layout));  // every culling backend's image (above)
  GpuTimer timer = create_timer(d, 64);
  Convergence c;
  std::vector<double> sum(ref.size(), 0.0);
  std::vector<float> mean(ref.size());
  double b1 = 0, b2 = 0, m1 = 0, mse1 = 0;
  for (uint32_t k = 1; k <= k_max; ++k) {
    set_frame(f, scene, k);
    render_frame(d, f, *backend, timer, k == 1);
    const float* p = static_cast<const float*>(f.indirect.data);
    std::vector<float> img(p, p + ref.size());
    if (k == 1) c.stats = read_vpl_stats(f);
    EXPECT_TRUE(all_finite(img)) << "seed " << k;
    ImageError e1 = image_error(img, ref);
    b1 += e1.mean_rel_bias, b2 += e1.mean_rel_bias * e1.mean_rel_bias, m1 += e1.rel_mse, mse1 += e1.rmse * e1.rmse;
    for (size_t i = 0; i < img.size(); ++i) sum[i] += img[i];
    if ((k & (k - 1)) != 0) continue;
    for (size_t i = 0; i < img.size(); ++i) mean[i] = float(i % 4 == 3 ? ref[i] : sum[i] / k);
    ImageError e = image_error(mean, ref);
    c.k.push_back(k), c.rmse.push_back(e.rmse), c.bias.push_back(e.mean_rel_bias);
  }
  b1 /= k_max, b2 /= k_max;
  c.frame_bias_std = std::sqrt(std::max(0.0, b2 - b1 * b1) * k_max / (k_max - 1.0));
  c.frame_rel_mse = m1 / k_max, c.frame_mse = mse1 / k_max;
  backend.reset(), timer = GpuTimer{}, f = Frontend{};  // their destruction is checked too
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages";
  return c;
}

void expect_converges(const Scene& scene, const char* what) {
  SCOPED_TRACE(what);
  // 3,228 VPLs at delta 2.5e-4 (half the scene's): one frame's mean relative bias has a standard
  // deviation of 1.2%, so the mean of K = 32 resolves 1% at ~5 sigma (0.2%). (At the scene's delta
  // it is 2.4% with 4x the VPLs, whose frames cost 4x as much.)
  FrameSettings s = small_frame(scene, 32, 18, 64, 1);
  s.delta = 2.5e-4f;
  Convergence c = converge(scene, s, 32);
  for (size_t k = 0; k < c.k.size(); ++k)
    std::printf("[beckmann] %s K %2.0f: rmse %.4g (%.3f of one frame's / sqrt(K)), mean rel bias %+.3f%%\n", what,
                c.k[k], c.rmse[k], c.rmse[k] / std::sqrt(c.frame_mse / c.k[k]), 100 * c.bias[k]);
  double slope = log_log_slope(c.k, c.rmse), sigma = c.frame_bias_std / std::sqrt(c.k.back());
  std::printf("[beckmann] %s: slope %.3f, one frame's bias std %.2f%% (%.3f%% at K 32), rel mse %.4g, VPLs/px %.1f\n",
              what, slope, 100 * c.frame_bias_std, 100 * sigma, c.frame_rel_mse, c.stats.glossy.vpls_per_pixel);
  EXPECT_GT(c.frame_bias_std, 0.003) << "the roulette barely changes the estimate: the test would resolve nothing";
  EXPECT_GT(slope, -0.7);
  EXPECT_LT(slope, -0.3);
  // Unbiased frames of variance sigma^2 give a K-mean of MSE sigma^2 / K; a bias b would add b^2.
  for (size_t k = 0; k < c.k.size(); ++k) {
    double ratio = c.rmse[k] / std::sqrt(c.frame_mse / c.k[k]);
    EXPECT_GT(ratio, 0.6) << "K " << c.k[k];
    EXPECT_LT(ratio, 1.6) << "K " << c.k[k];
  }
  EXPECT_LT(std::abs(c.bias.back()), 0.01);
  EXPECT_LT(std::abs(c.bias.back()), 5 * sigma);  // and within the statistics of the estimate
}

TEST(Beckmann, StochasticMeanConvergesToExactBeckmannSum) {
  expect_converges(load_scene("roughness-plane-beckmann"), "Beckmann");
}

TEST(Beckmann, StochasticMeanConvergesToExactBlinnPhongSum) {
  Scene scene = load_scene("roughness-plane-beckmann");
  scene.materials.at(0).ndf = SLC_NDF_BLINN_PHONG;
  expect_converges(scene, "Blinn-Phong");
}

}  // namespace
