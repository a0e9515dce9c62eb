// Culling-volume tests of harness/core/slc_math.h: conservativeness of vpl_bounds, clipped by the
// VPL's tangent plane (in_front_of_vpl), in float against the exact float acceptance test,
// tightness of the diffuse sphere and of the GGX spheroid, finite volumes on the hard cases (zero,
// tiny, huge, infinite and NaN flux, alpha 0, grazing and degenerate cos_i, extreme delta and
// extent) and scale invariance. test_estimator.cpp tests the estimate itself.
#include "random_vpl.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace {

using namespace slc::test;
using dvec3 = glm::dvec3;
using fvec3 = glm::vec3;
using VplF = slc::VplT<float>;
using VplD = slc::VplT<double>;

VplD to_double(const VplF& v) {
  VplD o;
  o.pos = dvec3(v.pos), o.normal = dvec3(v.normal), o.wi = dvec3(v.wi);
  o.flux = dvec3(v.flux), o.f0 = dvec3(v.f0);
  o.alpha = v.alpha, o.cos_i = v.cos_i, o.kind = v.kind;
  return o;
}

bool finite_bounds(const gpu::VplBounds& b) {
  for (const glm::vec4* f : {&b.sphere, &b.axis, &b.shape, &b.m0, &b.m1, &b.m2})
    for (int k = 0; k < 4; ++k)
      if (!std::isfinite((*f)[k])) return false;
  return true;
}

// ---------------------------------------------------------------------------------------------
// 1. Conservativeness in float.

struct BoundsCase {
  const char* name;
  int kind;                   // SLC_KIND_DIFFUSE, SLC_KIND_GLOSSY, or 2: alternate
  double alpha_lo, alpha_hi;  // log-uniform
  double cos_i;               // < 0: uniform in (0, 1]
  double xi;                  // < 0: slc::vpl_xi
  double flux_lo, flux_hi;    // log-uniform flux magnitude (times alpha^2 for glossy VPLs)
  double scale;               // scene scale s: positions, extent, dmin times s, delta over s^2
};

const BoundsCase kCases[] = {
    {"RandomDiffuse", SLC_KIND_DIFFUSE, 1, 1, -1, -1, 1e-2, 1e1, 1},
    {"RandomGgx", SLC_KIND_GLOSSY, 1e-2, 1, -1, -1, 1e-2, 1e1, 1},
    {"Alpha1em4", SLC_KIND_GLOSSY, 1e-4, 1e-4, -1, -1, 1e-2, 1e1, 1},
    {"Alpha1em3", SLC_KIND_GLOSSY, 1e-3, 1e-3, -1, -1, 1e-2, 1e1, 1},
    {"AlphaBelowMin", SLC_KIND_GLOSSY, 1e-5, 1e-5, -1, -1, 1e-2, 1e1, 1},  // floored to 1e-4
    {"Alpha1", SLC_KIND_GLOSSY, 1, 1, -1, -1, 1e-2, 1e1, 1},
    {"CosI1em6", SLC_KIND_GLOSSY, 1e-3, 1, 1e-6, -1, 1e-3, 1e0, 1},
    {"XiMin", 2, 1e-2, 1, -1, 0x1.0p-24, 1e-8, 1e-5, 1},
    {"HugeFlux", 2, 1e-4, 1, -1, -1, 1e2, 1e8, 1},
    {"TinyFlux", 2, 1e-2, 1, -1, -1, 1e-10, 1e-7, 1},
    {"Scale1em3", 2, 1e-2, 1, -1, -1, 1e-2, 1e1, 1e-3},
    {"Scale1e3", 2, 1e-2, 1, -1, -1, 1e-2, 1e1, 1e3},
};

constexpr double kExtent = 10, kDelta = 0.1, kDmin = 1e-3;
const char* const kBoundsNames[] = {"ellipsoid", "spheroid", "sphere"};  // by SLC_BOUNDS_*
const char* const kBoundsTitles[] = {"Ellipsoid", "Spheroid", "Sphere"};

struct Tally {
  long samples = 0, accepted = 0, violations = 0;
  int spheroids = 0, clamped = 0;  // VPLs whose volume is a spheroid / the scene ball
  double worst = 0;                // largest normalized distance (1 = on the volume) of a violating point
};

double bounds_excess(const gpu::VplBounds& b, fvec3 p) {
  dvec3 pd(p);
  if (b.axis.w > 0) {
    dvec3 q(glm::dot(dvec3(glm::vec3(b.m0)), pd) + b.m0.w, glm::dot(dvec3(glm::vec3(b.m1)), pd) + b.m1.w,
            glm::dot(dvec3(glm::vec3(b.m2)), pd) + b.m2.w);
    return glm::length(q);
  }
  return glm::length(pd - dvec3(glm::vec3(b.sphere))) / b.sphere.w;
}

Tally run_case(const BoundsCase& c, uint32_t bounds, int n_vpl, int n_per_vpl, uint64_t seed) {
  Rng r(seed);
  const double s = c.scale, extent = kExtent * s;
  const float delta = float(kDelta / (s * s)), dmin = float(kDmin * s), ext_f = float(extent);
  Tally t;
  for (int j = 0; j < n_vpl; ++j) {
    int kind = c.kind == 2 ? (j & 1) : c.kind;
    double alpha = kind == SLC_KIND_GLOSSY ? r.log_range(c.alpha_lo, c.alpha_hi) : 1;
    double cos_i = c.cos_i < 0 ? r.u01() : c.cos_i;
    double a_eff = std::max(alpha, SLC_ALPHA_MIN);
    double flux = r.log_range(c.flux_lo, c.flux_hi) * (kind == SLC_KIND_GLOSSY ? a_eff * a_eff : 1);
    // q away from the origin, as in a real scene: float spacing there is ~1e-7 of the extent.
    dvec3 pos = s * (dvec3(3, -2, 1.5) + dvec3(r.range(-3, 3), r.range(-3, 3), r.range(-3, 3)));
    VplF v = make_vpl(r, kind, pos, alpha, cos_i, flux);
    VplD vd = to_double(v);
    float xi = c.xi < 0 ? slc::vpl_xi(uint32_t(seed), uint32_t(j)) : float(c.xi);
    gpu::VplBounds b = slc::vpl_bounds<float>(v, xi, delta, ext_f, bounds);
    t.spheroids += b.axis.w > 0;
    t.clamped += b.axis.w == 0 && b.sphere.w >= ext_f;
    dvec3 q(v.pos), n(v.normal);
    dvec3 wr = glm::normalize(slc::mirror_dir(vd.wi, vd.normal));
    auto test_point = [&](dvec3 pd) {
      fvec3 p(pd);
      ++t.samples;
      dvec3 dv = dvec3(p) - q;
      if (glm::dot(dv, dv) > extent * extent) return;
      slc::Contribution<float> k = contrib_at(v, p, dmin);
      if (!slc::rr_accept(xi, delta, k.d2, k.ibar)) return;
      ++t.accepted;
      if (!slc::inside_bounds(b, p) || !slc::in_front_of_vpl(glm::vec3(v.pos), glm::vec3(v.normal), p)) {
        double e = bounds_excess(b, p);
        if (t.violations < 5)
          std::printf("  violation %s kind %d alpha %.3g cos_i %.3g xi %.3g: |p-q| %.9g, excess %.9g\n", c.name, kind,
                      alpha, cos_i, double(xi), glm::length(dv), e);
        ++t.violations;
        t.worst = std::max(t.worst, e);
      }
    };
    for (int i = 0; i < n_per_vpl;) {
      double mode = r.u();
      if (mode < 0.15) {  // uniform in the scene ball
        test_point(q + extent * std::cbrt(r.u()) * r.unit());
        ++i;
        continue;
      }
      // A direction: around the lobe (glossy: near wr, often in the plane of incidence), near wi
      // just out of that plane (where the ellipsoid's narrowing is tight), or any.
      dvec3 w;
      if (kind == SLC_KIND_GLOSSY && mode >= 0.75 && mode < 0.85) {
        dvec3 x = glm::cross(vd.normal, vd.wi), y = glm::cross(vd.wi, x);  // out of the plane, in it
        if (!(glm::length(x) > 1e-12)) x = around(vd.wi, 0, 0), y = glm::cross(vd.wi, x);
        double out = r.log_range(1e-4, 0.3), in = 0.3 * (r.u() - 0.5);
        w = glm::normalize(vd.wi + out * glm::normalize(x) + in * glm::normalize(y));
      } else if (kind == SLC_KIND_GLOSSY && mode < 0.75) {
        double spread = std::min(8 * a_eff, slc::kPi);
        double ang = spread * r.u() * r.u();
        dvec3 x = glm::normalize(vd.wi - glm::dot(vd.wi, wr) * wr);  // in the plane of incidence
        if (!(glm::length(vd.wi - glm::dot(vd.wi, wr) * wr) > 1e-12)) x = around(wr, 0, 0);
        dvec3 y = glm::cross(wr, x);
        double phi = mode < 0.45 ? (r.u() < 0.5 ? 0 : slc::kPi) : 2 * slc::kPi * r.u();
        w = glm::normalize(std::cos(ang) * wr + std::sin(ang) * (std::cos(phi) * x + std::sin(phi) * y));
      } else {  // any, or grazing the tangent plane on either side (the clip's slack), in one draw
        double u = r.u01();
        double cos_o = mode > 0.95 ? (u < 0.5 ? -1 : 1) * std::pow(10.0, -9 + 12 * std::fmod(2 * u, 0.5)) : u;
        w = around(n, cos_o, 2 * slc::kPi * r.u());
      }
      double ibar = slc::max3(slc::vpl_intensity(vd, w));
      double l = std::min(std::sqrt(ibar / (double(delta) * double(xi))), extent);
      if (!(l > 0)) l = extent * r.u();
      // Four distances along w: anywhere up to 1.05 l, and three straddling the boundary.
      test_point(q + l * 1.05 * r.u() * w);
      test_point(q + l * (1 + 2e-3 * (r.u() - 0.5)) * w);
      test_point(q + l * (1 + 2e-5 * (r.u() - 0.5)) * w);
      test_point(q + l * r.log_range(1e-5, 1.05) * w);
      i += 4;
    }
  }
  return t;
}

class Conservative : public ::testing::TestWithParam<std::tuple<int, uint32_t>> {};

TEST_P(Conservative, AcceptedPointsInsideBounds) {
  const BoundsCase& c = kCases[std::get<0>(GetParam())];
  uint32_t bounds = std::get<1>(GetParam());
  const int n_vpl = 100, n_per_vpl = 10000;  // 10^6 points per case
  Tally t = run_case(c, bounds, n_vpl, n_per_vpl, 1234 + 17 * std::get<0>(GetParam()));
  std::printf("  %-14s %-9s samples %ld accepted %ld violations %ld worst %.6g (VPLs: %d spheroids, %d scene balls)\n",
              c.name, kBoundsNames[bounds], t.samples, t.accepted, t.violations, t.worst, t.spheroids, t.clamped);
  EXPECT_GE(t.samples, long(n_vpl) * n_per_vpl);
  EXPECT_GT(t.accepted, 1000) << "too few accepted samples: the test has no teeth";
  // Most volumes must be real (not the scene ball), and the ellipsoid modes must make ellipsoids.
  // HugeFlux exists to reach the clamp to the scene ball.
  if (std::string(c.name) == "HugeFlux")
    EXPECT_GT(t.clamped, n_vpl / 2);
  else
    EXPECT_LT(t.clamped, n_vpl / 2);
  if (bounds != SLC_BOUNDS_SPHERE && c.kind != SLC_KIND_DIFFUSE) {
    EXPECT_GT(t.spheroids, n_vpl / 10);
  }
  EXPECT_EQ(t.violations, 0) << "accepted points outside the culling volume, worst " << t.worst;
}

INSTANTIATE_TEST_SUITE_P(Cases, Conservative,
                         ::testing::Combine(::testing::Range(0, int(std::size(kCases))),
                                            ::testing::Values(SLC_BOUNDS_ELLIPSOID, SLC_BOUNDS_SPHEROID,
                                                              SLC_BOUNDS_SPHERE)),
                         [](const auto& info) {
                           return std::string(kCases[std::get<0>(info.param)].name) + "_" +
                                  kBoundsTitles[std::get<1>(info.param)];
                         });

// ---------------------------------------------------------------------------------------------
// 2. Tightness.

TEST(Tightness, DiffuseSphereTouchesAtMagicAngle) {
  const double theta_star = std::acos(1 / std::sqrt(3.0));
  EXPECT_NEAR(theta_star * 180 / slc::kPi, 54.7356, 1e-4);
  for (double R : {1e-3, 1.0, 7.5, 1e3}) {
    double off = slc::diffuse_sphere_offset(R), rad = slc::diffuse_sphere_radius(R);
    // Iso-surface point at angle theta from n (n = z), in the xz plane.
    auto excess = [&](double th) {
      double d = R * std::sqrt(std::cos(th));
      return std::hypot(d * std::sin(th), d * std::cos(th) - off) - rad;
    };
    EXPECT_NEAR(excess(theta_star), 0, 1e-9 * R);
    double worst = -1e300, worst_th = 0;
    const int N = 200000;
    for (int i = 0; i <= N; ++i) {
      double th = 0.5 * slc::kPi * i / N;
      double e = excess(th);
      EXPECT_LE(e, 1e-9 * R) << "theta " << th;
      if (e > worst) worst = e, worst_th = th;
      // Strictly inside away from the touching angle.
      if (std::abs(th - theta_star) > 1e-2) {
        EXPECT_LT(e, -1e-6 * R) << "theta " << th;
      }
    }
    EXPECT_NEAR(worst_th, theta_star, 1e-4);
  }
}

// Spheroid equation value sqrt(((x - a e)/a)^2 + (y/b)^2) of a point at distance d, angle th
// from the axis, computed in double from the given (float or double) a, b, e.
double spheroid_scale(double d, double th, double a, double b, double e) {
  double x = d * std::cos(th), y = d * std::sin(th);
  return std::sqrt(std::pow((x - a * e) / a, 2) + std::pow(y / b, 2));
}

template <class T>
double worst_spheroid_error(double alpha_d, Rng& r, int n) {
  const T alpha = T(alpha_d), cos_i = T(r.u01()), flux = T(r.log_range(1e-2, 1e2));
  const T delta = T(0.3), xi = T(r.u01());
  T range = slc::ggx_range(flux, cos_i, alpha, delta, xi);
  slc::Spheroid<T> s = slc::ggx_spheroid(range, alpha);
  double worst = 0;
  for (int i = 0; i <= n; ++i) {
    // theta/2 in [0, pi/2]: dense near 0 where the lobe is (every 7th uniform, and the end
    // points). c = cos(theta/2) is rounded to T first and theta taken from it, so that the test
    // measures ggx_d and the spheroid, not the rounding of the input angle.
    double t = double(i) / n;
    double half = i % 7 == 3 ? 0.5 * slc::kPi * r.u() : std::min(0.5 * slc::kPi, 40 * alpha_d * t * t * t);
    if (i == n) half = 0.5 * slc::kPi;
    T c = T(std::cos(half));
    double th = 2 * std::acos(double(c));
    T ibar = flux * slc::ggx_g1_over_cos(cos_i, alpha) / T(4) * slc::ggx_d(c, alpha);
    T d = std::sqrt(ibar / (delta * xi));
    double sc = spheroid_scale(double(d), th, double(s.a), double(s.b), double(s.e));
    worst = std::max(worst, std::abs(sc - 1));
  }
  return worst;
}

// The worst relative spheroid error over 61 alphas from 1 down to 10^-DECADES.
template <class T>
double worst_over_alphas(Rng& r, double decades) {
  double worst = 0;
  for (int k = 0; k <= 60; ++k)
    worst = std::max(worst, worst_spheroid_error<T>(std::pow(10.0, -decades * k / 60), r, 4000));
  return worst;
}

TEST(Tightness, GgxIsoSurfaceIsSpheroidFloat) {
  Rng r(7);
  double worst = worst_over_alphas<float>(r, 3);  // alpha 1 ... 1e-3
  std::printf("  float worst relative spheroid error %.3g\n", worst);
  EXPECT_LE(worst, 1e-6);
}

TEST(Tightness, GgxIsoSurfaceIsSpheroidDouble) {
  Rng r(8);
  double worst = worst_over_alphas<double>(r, 2);  // alpha 1 ... 1e-2
  std::printf("  double worst relative spheroid error %.3g\n", worst);
  EXPECT_LE(worst, 1e-11);
}

// Ibar(w) of the glossy VPL <= Phibar G1/(4 cos_i) D(cos(theta/2)), theta = angle(w, wr):
// arccos(wh.n) >= theta/2 and G2 <= G1 and F <= 1.
TEST(Tightness, GgxBoundHolds) {
  Rng r(9);
  long checked = 0, violations = 0;
  double worst = 0, tightest = 0;
  for (int i = 0; i < 1000000; ++i) {
    double alpha = r.log_range(1e-3, 1);
    VplD v;
    v.kind = SLC_KIND_GLOSSY;
    v.normal = r.unit();
    v.cos_i = r.u01();
    v.wi = around(v.normal, v.cos_i, 2 * slc::kPi * r.u());
    v.alpha = alpha;
    v.flux = dvec3(r.range(0.1, 1), r.range(0.1, 1), r.range(0.1, 1));
    v.f0 = dvec3(r.u(), r.u(), r.u());
    dvec3 wr = slc::mirror_dir(v.wi, v.normal);
    dvec3 w;
    if (i % 3 == 0) {
      w = around(v.normal, r.u01(), 2 * slc::kPi * r.u());
    } else {  // near wr (in the plane of incidence every other time: equality there)
      dvec3 x = v.wi - glm::dot(v.wi, wr) * wr;
      x = glm::length(x) > 1e-9 ? glm::normalize(x) : around(wr, 0, 0);
      double ang = std::min(slc::kPi, 6 * alpha * r.u());
      dvec3 y = i % 3 == 1 ? dvec3(0) : glm::cross(wr, x) * (r.u() - 0.5);
      w = glm::normalize(std::cos(ang) * wr + std::sin(ang) * glm::normalize(x * (r.u() < 0.5 ? 1.0 : -1.0) + y));
    }
    if (!(glm::dot(w, v.normal) > 0)) continue;
    double ibar = slc::max3(slc::vpl_intensity(v, w));
    double theta = std::atan2(glm::length(glm::cross(w, wr)), glm::dot(w, wr));
    double bound =
        slc::max3(v.flux) * slc::ggx_g1_over_cos(v.cos_i, alpha) / 4 * slc::ggx_d(std::cos(theta / 2), alpha);
    ++checked;
    if (!(ibar <= bound * (1 + 1e-9))) ++violations, worst = std::max(worst, ibar / bound);
    tightest = std::max(tightest, ibar / bound);
  }
  std::printf("  GGX bound: %ld pairs, max Ibar/bound %.12g\n", checked, tightest);
  EXPECT_GE(checked, 600000);
  EXPECT_EQ(violations, 0) << "worst ratio " << worst;
  EXPECT_GT(tightest, 0.5);  // the bound is not vacuous
}

// ---------------------------------------------------------------------------------------------
// 3. Hard cases stay finite.

TEST(HardCases, BoundsFinite) {
  Rng r(21);
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const float fluxes[] = {0.f, 1e-45f, 1e-30f, 1e-6f, 1.f, 1e20f, 1e30f, 3e38f, inf, nan};
  const float alphas[] = {0.f, 1e-4f, 1e-3f, 0.5f, 1.f};
  const float cosis[] = {-0.5f, 0.f, 1e-6f, 0.5f, 1.f};  // (-0.5: degenerate input, must stay finite)
  const float xis[] = {0x1.0p-24f, 0.5f, 1.f};
  const float deltas[] = {1e-30f, 1e-3f, 1.f, 1e10f};
  long n = 0;
  for (int kind : {SLC_KIND_DIFFUSE, SLC_KIND_GLOSSY})
    for (float flux : fluxes)
      for (float alpha : alphas)
        for (float cos_i : cosis)
          for (float xi : xis)
            for (float delta : deltas)
              for (float extent : {1e-3f, 10.f, 1e4f})
                for (uint32_t bounds : {SLC_BOUNDS_ELLIPSOID, SLC_BOUNDS_SPHEROID, SLC_BOUNDS_SPHERE}) {
                  VplF v = make_vpl(r, kind, dvec3(r.range(-1, 1), 2, 3) * double(extent), 0.5,
                                    std::max(double(cos_i), 1e-7), 1);
                  v.alpha = alpha, v.cos_i = cos_i;
                  v.flux = fvec3(flux, flux * 0.5f, flux * 0.25f);
                  gpu::VplBounds b = slc::vpl_bounds<float>(v, xi, delta, extent, bounds);
                  ++n;
                  ASSERT_TRUE(finite_bounds(b))
                      << "kind " << kind << " flux " << flux << " alpha " << alpha << " cos_i " << cos_i << " xi " << xi
                      << " delta " << delta << " extent " << extent;
                  EXPECT_GE(b.sphere.w, 0.f);
                  // A sphere is clamped to the scene ball (a spheroid needle may be longer).
                  const float ball =
                      extent * (1 + slc::kBoundMargin) + slc::kPosMargin * (slc::max3(glm::abs(v.pos)) + extent);
                  if (b.axis.w == 0.f) {
                    EXPECT_LE(b.sphere.w, ball * (1 + 1e-6f));
                  }
                  if (!(flux > 0) || !std::isfinite(flux)) {
                    EXPECT_EQ(b.sphere.w, 0.f) << "flux " << flux;
                    EXPECT_EQ(b.axis.w, 0.f);
                  } else if (flux >= 1e20f && delta <= 1.f) {
                    EXPECT_NEAR(b.sphere.w, ball, 1e-5 * extent);
                  }
                  // A zero-radius volume contains no point but (at most) its centre.
                  if (b.sphere.w == 0.f) {
                    EXPECT_FALSE(slc::inside_bounds(b, glm::vec3(v.pos) + glm::vec3(extent)));
                  }
                }
  EXPECT_GT(n, 10000);
}

// ---------------------------------------------------------------------------------------------
// 4. Scale invariance.

TEST(ScaleInvariance, BoundsAndContributionScale) {
  Rng r(41);
  long compared = 0, compared_c = 0;
  for (double s : {1e-3, 1e3}) {
    for (int i = 0; i < 2000; ++i) {
      int kind = i & 1;
      double alpha = r.log_range(1e-3, 1);
      VplF v = make_vpl(r, kind, dvec3(r.range(-5, 5), r.range(-5, 5), r.range(-5, 5)), alpha, r.u01(),
                        r.log_range(1e-2, 1e1) * (kind ? alpha * alpha : 1));
      VplF vs = v;
      vs.pos = fvec3(dvec3(v.pos) * s);
      const float xi = slc::vpl_xi(5, uint32_t(i)), delta = 0.1f, extent = 10, dmin = 1e-2f;
      const float delta_s = float(delta / (s * s)), extent_s = float(extent * s), dmin_s = float(dmin * s);
      for (uint32_t bounds : {SLC_BOUNDS_ELLIPSOID, SLC_BOUNDS_SPHEROID, SLC_BOUNDS_SPHERE}) {
        gpu::VplBounds b = slc::vpl_bounds<float>(v, xi, delta, extent, bounds);
        gpu::VplBounds bs = slc::vpl_bounds<float>(vs, xi, delta_s, extent_s, bounds);
        ASSERT_EQ(b.axis.w, bs.axis.w);
        double R = b.sphere.w, L = R + glm::length(dvec3(glm::vec3(b.sphere)));
        EXPECT_NEAR(bs.sphere.w / s / R, 1, 1e-5);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(bs.sphere[k] / s, b.sphere[k], 1e-5 * L);
        if (b.axis.w > 0) {
          EXPECT_NEAR(bs.shape.x / s / b.shape.x, 1, 1e-5);
          EXPECT_NEAR(bs.shape.y / s / b.shape.y, 1, 1e-5);
          EXPECT_NEAR(bs.shape.z / s / b.shape.z, 1, 1e-5);
          for (int k = 0; k < 3; ++k) EXPECT_NEAR(bs.axis[k], b.axis[k], 1e-5);
          for (auto [m, ms] : {std::pair{b.m0, bs.m0}, std::pair{b.m1, bs.m1}, std::pair{b.m2, bs.m2}}) {
            double scale = glm::length(dvec3(glm::vec3(m)));
            for (int k = 0; k < 3; ++k) EXPECT_NEAR(ms[k] * s, m[k], 1e-5 * scale);
            EXPECT_NEAR(ms.w, m.w, 1e-5 * scale * L);
          }
        }
        ++compared;
      }
      // Contributions scale by 1 / s^2, Ibar is unchanged, d2 scales by s^2, acceptance agrees.
      // Double: any alpha. Float: the direction's rounding (~1e-7 rad) moves Ibar by ~1e-7 /
      // alpha (and |p| 6e-8 of rounding when scaled by s), so float is held to 1e-4 where
      // alpha >= 0.1 (diffuse: always); the volumes themselves hold 1e-5 in float above.
      VplD vd = to_double(v), vds = vd;
      vds.pos = vd.pos * s;
      bool float_ok = kind == SLC_KIND_DIFFUSE || alpha >= 0.1;
      for (int k = 0; k < 20; ++k) {
        // (Points at >= 1 from q: float positions near 5 carry ~3e-7 of absolute rounding.)
        dvec3 p = dvec3(v.pos) + r.log_range(1, 10) * r.unit();
        dvec3 nz = r.unit(), wv = r.unit();
        if (glm::dot(nz, dvec3(v.pos) - p) < 0) nz = -nz;
        if (glm::dot(wv, nz) < 0) wv = -wv;
        auto c = slc::vpl_contribution(vd, p, nz, wv, dvec3(0.6), dvec3(0.3), 0.4, double(dmin));
        auto cs = slc::vpl_contribution(vds, p * s, nz, wv, dvec3(0.6), dvec3(0.3), 0.4, double(dmin) * s);
        EXPECT_NEAR(cs.d2 / (s * s) / c.d2, 1, 1e-12);
        EXPECT_NEAR(cs.ibar, c.ibar, 1e-9 * c.ibar);
        EXPECT_EQ(slc::rr_accept(double(xi), double(delta), c.d2, c.ibar),
                  slc::rr_accept(double(xi), double(delta) / (s * s), cs.d2, cs.ibar))
            << "borderline?";
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(cs.c[ch] * s * s, c.c[ch], 1e-9 * c.c[ch]);
        // Float: away from the horizons, where I ~ cos_o turns 1e-7 of rounding into any ratio.
        dvec3 wdir = glm::normalize(p - dvec3(v.pos));
        if (!float_ok || glm::dot(wdir, dvec3(v.normal)) < 0.05 || glm::dot(-wdir, nz) < 0.05) continue;
        fvec3 pf(p), pfs(dvec3(pf) * s);
        auto cf = slc::vpl_contribution(v, pf, fvec3(nz), fvec3(wv), fvec3(0.6f), fvec3(0.3f), 0.4f, dmin);
        auto cfs = slc::vpl_contribution(vs, pfs, fvec3(nz), fvec3(wv), fvec3(0.6f), fvec3(0.3f), 0.4f, dmin_s);
        EXPECT_NEAR(cfs.d2 / (s * s), cf.d2, 1e-5 * cf.d2);
        EXPECT_NEAR(cfs.ibar, cf.ibar, 1e-4 * cf.ibar);
        for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(double(cfs.c[ch]) * s * s, cf.c[ch], 1e-4 * cf.c[ch]);
        ++compared_c;
      }
    }
  }
  EXPECT_GT(compared_c, 5000);
  EXPECT_EQ(compared, 12000);
}

}  // namespace
