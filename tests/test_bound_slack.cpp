// slcbench bound-slack (harness/core/bound_slack.h): its shares are the volumes they claim to be,
// where those are known in closed form, and its steps nest on every sampled point (each bound
// holds every point of the next: the Fresnel bound, the narrowing out of the plane of incidence,
// G2 <= G1 and Jakob's D bound, in double).
#include "bound_slack.h"
#include "slc_math.h"

#include <gtest/gtest.h>

#include <random>

namespace {

using slc::SlackCase;
using slc::SlackShares;

constexpr int64_t kSamples = 200000;

// |share - expected| within 4 binomial sigmas of the samples (and a little float room).
void expect_share(int64_t count, double expected, const char* what) {
  double p = double(count) / kSamples, sigma = std::sqrt(std::max(expected * (1 - expected), 1e-12) / kSamples);
  EXPECT_NEAR(p, expected, 4 * sigma + 1e-9) << what;
}

}  // namespace

// The diffuse sphere (centre 0.4387 R above q, radius 0.6204 R): the cap behind the tangent plane
// is pi t^2 (3 rho - t) / 3 with t = rho - offset, and the accepted region d < R sqrt(cos theta)
// has volume 2 pi R^3 / 3 * integral of cos^(3/2) = 4 pi R^3 / 15.
TEST(BoundSlack, DiffuseSharesAreTheClosedFormVolumes) {
  SlackShares s = slc::bound_slack({SLC_KIND_DIFFUSE, 1, 0, 0}, kSamples, 1);
  double rho = slc::diffuse_sphere_radius(1.0), t = rho - slc::diffuse_sphere_offset(1.0);
  double sphere = 4 * slc::kPi / 3 * rho * rho * rho;
  expect_share(s.behind, slc::kPi * t * t * (3 * rho - t) / 3 / sphere, "cap behind the plane");
  expect_share(s.accepted, 4 * slc::kPi / 15 / sphere, "accepted region");
  EXPECT_EQ(s.behind + s.sphere + s.accepted, s.samples);
  EXPECT_EQ(s.out_of_order, 0);
}

// The Fresnel bound scales the range by sqrt(Fmax) about the focus, so it keeps Fmax^(3/2) of the
// volume. At alpha 1 the volume is the ball about q (D is constant, so the D step removes
// nothing), and the tangent plane through q halves it.
TEST(BoundSlack, FresnelBoundAndPlaneRemoveTheirVolumes) {
  for (double f0 : {0.04, 0.5, 0.9})
    for (double angle : {0.0, 45.0, 80.0}) {
      SlackCase c{SLC_KIND_GLOSSY, 1, angle, f0};
      SlackShares s = slc::bound_slack(c, kSamples, 2);
      std::string what = "f0 " + std::to_string(f0) + ", theta_i " + std::to_string(angle);
      double cos_i = std::cos(angle * slc::kPi / 180);
      double fmax = slc::fresnel_flux_bar(glm::dvec3(1), glm::dvec3(f0), cos_i);
      expect_share(s.fresnel_bound, 1 - std::pow(fmax, 1.5), (what + ": Fresnel bound").c_str());
      expect_share(s.behind, std::pow(fmax, 1.5) / 2, (what + ": behind the plane").c_str());
      EXPECT_EQ(s.ndf, 0) << what;
    }
}

// At normal incidence wr = n, and the half vector's angle is exactly theta / 2 [Jakob14]: the D
// bound is exact, so the D step removes nothing; elsewhere it removes a share that grows with
// theta_i (out of the plane of incidence the half vector turns faster).
TEST(BoundSlack, JakobBoundExactAtNormalIncidenceOnly) {
  for (double alpha : {0.4, 0.1, 0.05}) {
    SlackShares normal = slc::bound_slack({SLC_KIND_GLOSSY, alpha, 0, 0.9}, kSamples, 3);
    SlackShares oblique = slc::bound_slack({SLC_KIND_GLOSSY, alpha, 60, 0.9}, kSamples, 3);
    EXPECT_LE(normal.ndf + normal.out_of_plane, kSamples / 100000) << "alpha " << alpha;
    EXPECT_GT(oblique.ndf, kSamples / 10) << "alpha " << alpha;
    EXPECT_GT(oblique.out_of_plane, kSamples / 20) << "alpha " << alpha << ": the narrowing removes nothing";
  }
}

// The narrowing's derivation (slc_math.h, ggx_out_of_plane_scale), in double with n = z and wi in
// xz: sin^2(h, n) - sin^2(theta / 2) is sin_i^2 (w.y)^2 / (2 (1 + wi.w)); the D bound's region,
// d (alpha^2 + (1 - alpha^2) sin^2 h) < 1, lies inside the narrowed spheroid along every direction
// (radial functions from q compared); and no smaller factor does, since just out of the plane near
// wi the two meet.
TEST(BoundSlack, NarrowedSpheroidHoldsTheDRegionTightly) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  auto radius_d = [](glm::dvec3 wi, glm::dvec3 w, double alpha) {  // of the exact-D region
    glm::dvec3 h = glm::normalize(wi + w);
    return 1 / (alpha * alpha + (1 - alpha * alpha) * (1 - h.z * h.z));
  };
  auto radius_e = [](glm::dvec3 wr, glm::dvec3 w, double alpha, double k) {  // of the narrowed spheroid
    glm::dvec3 t2(0, 1, 0), t1 = glm::cross(t2, wr);
    double A = (1 + alpha * alpha) / 2, B = (1 - alpha * alpha) / 2, y = glm::dot(w, t2) / k;
    double g = std::sqrt(glm::dot(w, wr) * glm::dot(w, wr) + glm::dot(w, t1) * glm::dot(w, t1) + y * y);
    return 1 / (A * g - B * glm::dot(w, wr));
  };
  int tight = 0;
  for (int c = 0; c < 200; ++c) {
    double ti = 1.5 * u(rng), alpha = 0.01 + 0.99 * u(rng), s = std::sin(ti);
    glm::dvec3 wi(s, 0, std::cos(ti)), wr(-s, 0, std::cos(ti));
    double k = slc::ggx_out_of_plane_scale(s * s, alpha);
    double least = 2;
    for (int i = 0; i < 2000; ++i) {
      double z = u(rng), phi = 2 * slc::kPi * u(rng), r = std::sqrt(1 - z * z);
      glm::dvec3 w(r * std::cos(phi), r * std::sin(phi), z), h = glm::normalize(wi + w);
      ASSERT_NEAR((1 - h.z * h.z) - (1 - glm::dot(wr, w)) / 2, s * s * w.y * w.y / (2 * (1 + glm::dot(wi, w))), 1e-12);
      ASSERT_GE(radius_e(wr, w, alpha, k), radius_d(wi, w, alpha) * (1 - 1e-12))
          << "theta_i " << ti << " alpha " << alpha;
      // Near wi, a little out of the plane: the narrowed spheroid's margin over the region.
      glm::dvec3 near =
          glm::normalize(wi + 1e-3 * glm::dvec3(0, 1, 0) + 1e-2 * (u(rng) - 0.5) * glm::dvec3(wi.z, 0, -wi.x));
      least = std::min(least, radius_e(wr, near, alpha, k) / radius_d(wi, near, alpha));
    }
    tight += least < 1 + 1e-5;
    if (s > 0.1 && alpha < 0.9) {  // narrowed 1 % more, it misses the region there
      double k2 = k * (1 - 1e-2), worst = 2;
      for (double e : {1e-3, 1e-2, 3e-2}) {
        glm::dvec3 near = glm::normalize(wi + e * glm::dvec3(0, 1, 0));
        worst = std::min(worst, radius_e(wr, near, alpha, k2) / radius_d(wi, near, alpha));
      }
      EXPECT_LT(worst, 1) << "theta_i " << ti << " alpha " << alpha;
    }
  }
  EXPECT_GT(tight, 150) << "the narrowed spheroid should touch the region near wi";
}

// Every step holds every point of the next one, over a grid that reaches grazing incidence, F0 0
// and 1, and the narrowest lobes; where F0 > 0 some points are accepted (F0 0 reflects nothing at
// the lobe's peak at normal incidence).
TEST(BoundSlack, StepsNest) {
  int cases = 0;
  for (double f0 : {0.0, 0.04, 1.0})
    for (double angle : {0.0, 30.0, 70.0, 89.0})
      for (double alpha : {1.0, 0.3, 0.01}) {
        SlackShares s = slc::bound_slack({SLC_KIND_GLOSSY, alpha, angle, f0}, 20000, 4 + cases++);
        EXPECT_EQ(s.out_of_order, 0) << "f0 " << f0 << ", theta_i " << angle << ", alpha " << alpha;
        EXPECT_EQ(s.fresnel_bound + s.behind + s.out_of_plane + s.ndf + s.masking + s.fresnel + s.accepted, s.samples);
        if (f0 > 0) {
          EXPECT_GT(s.accepted, 0) << "f0 " << f0 << ", theta_i " << angle << ", alpha " << alpha;
        }
      }
}
