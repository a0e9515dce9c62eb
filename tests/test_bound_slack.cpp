// slcbench bound-slack (harness/core/bound_slack.h): its shares are the volumes they claim to be,
// where those are known in closed form, and its steps nest on every sampled point (each bound
// holds every point of the next: the Fresnel bound, G2 <= G1 and Jakob's D bound, in double).
#include "bound_slack.h"
#include "slc_math.h"

#include <gtest/gtest.h>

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
    EXPECT_LE(normal.ndf, kSamples / 100000) << "alpha " << alpha;
    EXPECT_GT(oblique.ndf, kSamples / 10) << "alpha " << alpha;
  }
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
        EXPECT_EQ(s.fresnel_bound + s.behind + s.ndf + s.masking + s.fresnel + s.accepted, s.samples);
        if (f0 > 0) {
          EXPECT_GT(s.accepted, 0) << "f0 " << f0 << ", theta_i " << angle << ", alpha " << alpha;
        }
      }
}
