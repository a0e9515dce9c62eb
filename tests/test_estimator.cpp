// The stochastic estimate of harness/core/slc_math.h on the CPU: the stable G1/cos against the
// naive Lambda form, finite contributions and weights on the hard cases (d -> 0, the mirror peak
// at alpha 1e-4, grazing and tangent receivers), the xi hash (uniform on (0, 1], seeds
// uncorrelated) and the Russian roulette's unbiasedness over xi. test_bounds.cpp tests the
// culling volumes.
#include "random_vpl.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

namespace {

using namespace slc::test;
using dvec3 = glm::dvec3;
using fvec3 = glm::vec3;
using VplF = slc::VplT<float>;

// ---------------------------------------------------------------------------------------------
// 1. G1 / cos in the stable form.

double naive_g1_over_cos(double c, double alpha) {
  double tan2 = (1 - c * c) / (c * c);
  double lambda = (-1 + std::sqrt(1 + alpha * alpha * tan2)) / 2;
  return 1 / (1 + lambda) / c;
}

TEST(G1OverCos, MatchesNaiveLambdaForm) {
  Rng r(11);
  long compared = 0;
  for (int i = 0; i < 200000; ++i) {
    double alpha = i % 5 == 0 ? 1.0 : r.log_range(1e-4, 1);
    double c = i % 3 == 0 ? r.log_range(1e-6, 1) : r.u01();
    double naive = naive_g1_over_cos(c, alpha);
    if (!std::isfinite(naive)) continue;
    ++compared;
    EXPECT_NEAR(slc::ggx_g1_over_cos(c, alpha) / naive, 1, 1e-6) << c << " " << alpha;
    // Float, against the naive form on the float-rounded inputs.
    float cf = float(c), af = float(alpha);
    double naive_f = naive_g1_over_cos(double(cf), double(af));
    EXPECT_NEAR(double(slc::ggx_g1_over_cos(cf, af)) / naive_f, 1, 1e-6) << c << " " << alpha;
  }
  EXPECT_GT(compared, 190000);
}

TEST(G1OverCos, FiniteAtGrazing) {
  for (double alpha : {1e-4, 1e-3, 0.1, 1.0}) {
    for (double c : {1e-6, 0.0}) {
      double g = slc::ggx_g1_over_cos(c, alpha);
      float gf = slc::ggx_g1_over_cos(float(c), float(alpha));
      EXPECT_TRUE(std::isfinite(g) && g > 0) << c << " " << alpha;
      EXPECT_TRUE(std::isfinite(gf) && gf > 0) << c << " " << alpha;
      EXPECT_LE(g, 2 / alpha * (1 + 1e-12));  // the limit 2 / alpha at cos_i = 0
      if (c == 0) {
        EXPECT_NEAR(g, 2 / alpha, 1e-12 * 2 / alpha);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Hard cases stay finite.

TEST(HardCases, ContributionFinite) {
  Rng r(22);
  for (int kind : {SLC_KIND_DIFFUSE, SLC_KIND_GLOSSY})
    for (float alpha : {1e-4f, 1e-3f, 1.f})
      for (float cos_i : {1e-6f, 0.5f, 1.f})
        for (int i = 0; i < 200; ++i) {
          VplF v = make_vpl(r, kind, dvec3(1, 2, 3), alpha, cos_i, 1);
          fvec3 wr = slc::mirror_dir(v.wi, v.normal);
          fvec3 t1, t2;
          slc::orthonormal_basis(v.normal, t1, t2);
          const float dmin = 1e-3f;
          std::vector<fvec3> pts = {
              v.pos,                                                 // d = 0
              v.pos + 1e-30f * v.normal,                             // d -> 0
              v.pos + 0.5f * wr,                                     // mirror direction (alpha 1e-4: the peak)
              v.pos + 1e-4f * wr,                                    // inside dmin along the peak
              v.pos + 0.5f * glm::normalize(t1 + 1e-6f * v.normal),  // grazing
              v.pos + 0.5f * t1,                                     // tangent
              v.pos - 0.5f * v.wi,                                   // opposite wi (h = 0 if it got through)
              v.pos + glm::vec3(float(r.u()), float(r.u()), float(r.u())),
          };
          for (fvec3 p : pts) {
            fvec3 nz = r.u() < 0.5 ? -v.normal : fvec3(r.unit());
            fvec3 wv = fvec3(r.unit());
            slc::Contribution<float> c = slc::vpl_contribution(v, p, nz, wv, fvec3(0.8f), fvec3(0.5f), alpha, dmin);
            for (int k = 0; k < 3; ++k)
              EXPECT_TRUE(std::isfinite(c.c[k]) && c.c[k] >= 0) << kind << " " << alpha << " " << cos_i;
            EXPECT_TRUE(std::isfinite(c.ibar) && c.ibar >= 0);
            EXPECT_GE(c.d2, dmin * dmin);
            float wgt = slc::rr_weight(0.1f, c.d2, c.ibar, false);
            if (slc::rr_accept(0.5f, 0.1f, c.d2, c.ibar)) {
              EXPECT_TRUE(std::isfinite(wgt)) << wgt;
            }
          }
        }
}

// ---------------------------------------------------------------------------------------------
// 3. The xi hash.

TEST(Xi, InUnitIntervalAndUniform) {
  double sum = 0;
  std::array<long, 16> bins{};
  const int N = 100000;
  float lo = 2, hi = -1;
  for (uint32_t seed : {0u, 1u, 12345u, 0xffffffffu}) {
    for (uint32_t j = 0; j < uint32_t(N); ++j) {
      float xi = slc::vpl_xi(seed, j);
      ASSERT_GT(xi, 0.f);
      ASSERT_LE(xi, 1.f);
      lo = std::min(lo, xi), hi = std::max(hi, xi);
      if (seed == 12345u) {
        sum += xi;
        bins[std::min(15, int(xi * 16))]++;
      }
    }
  }
  EXPECT_GE(lo, 0x1.0p-24f);
  EXPECT_NEAR(sum / N, 0.5, 1e-2);
  double chi2 = 0, expect = N / 16.0;
  for (long b : bins) chi2 += (b - expect) * (b - expect) / expect;
  std::printf("  xi: mean %.5f chi2(15 dof) %.4f min %.3g max %.7f\n", sum / N, chi2, double(lo), double(hi));
  EXPECT_LT(chi2, 60);     // p ~ 1e-7 for 15 degrees of freedom
  EXPECT_GT(hi, 0.9999f);  // the whole of (0, 1] is reached
  EXPECT_LT(lo, 1e-4f);
}

TEST(Xi, SeedsGiveDifferentSequences) {
  const int N = 1000;
  for (uint32_t s0 = 0; s0 < 20; ++s0) {
    uint32_t s1 = s0 + 1 + s0 * 7919u;
    int same = 0;
    double corr = 0;
    for (uint32_t j = 0; j < uint32_t(N); ++j) {
      float a = slc::vpl_xi(s0, j), b = slc::vpl_xi(s1, j);
      same += a == b;
      corr += (a - 0.5) * (b - 0.5);
    }
    EXPECT_LT(same, 5) << s0 << " " << s1;
    EXPECT_LT(std::abs(corr / N * 12), 0.15) << "correlated seeds " << s0 << " " << s1;
  }
  // Within one seed, different j differ.
  int repeats = 0;
  for (uint32_t j = 1; j < 10000; ++j) repeats += slc::vpl_xi(3, j) == slc::vpl_xi(3, j - 1);
  EXPECT_LT(repeats, 5);
}

// ---------------------------------------------------------------------------------------------
// 4. Russian roulette unbiasedness.

TEST(RussianRoulette, UnbiasedOverXi) {
  Rng r(31);
  int tested = 0;
  for (int kind : {SLC_KIND_DIFFUSE, SLC_KIND_GLOSSY}) {
    for (int trial = 0; trial < 4; ++trial) {
      VplF v = make_vpl(r, kind, dvec3(1, 2, 3), 0.3, 0.7, 1);
      dvec3 w = kind == SLC_KIND_GLOSSY ? dvec3(slc::mirror_dir(v.wi, v.normal)) : around(dvec3(v.normal), 0.6, 1.0);
      fvec3 nz = fvec3(-w);
      const float dmin = 1e-3f;
      slc::Contribution<float> c0 = contrib_at(v, fvec3(dvec3(v.pos) + w), dmin);
      // delta such that P(z) = 0.05 .. 0.5 at the point (beyond the deterministic range).
      double P = 0.05 + 0.45 * trial / 3;
      float delta = float(c0.ibar / (P * c0.d2));
      slc::Contribution<float> c =
          slc::vpl_contribution(v, fvec3(dvec3(v.pos) + w), nz, nz, fvec3(0.7f), fvec3(0.04f), 0.5f, dmin);
      ASSERT_GT(slc::max3(c.c), 0.f);
      ASSERT_LT(c.ibar / (delta * c.d2), 1.f);  // not always accepted: the roulette matters
      dvec3 sum(0);
      long acc = 0;
      const int N = 1000000;
      for (int k = 0; k < N; ++k) {
        float xi = slc::vpl_xi(777u + trial + 10 * kind, uint32_t(k));
        if (slc::rr_accept(xi, delta, c.d2, c.ibar)) {
          sum += dvec3(c.c) * double(slc::rr_weight(delta, c.d2, c.ibar, false));
          ++acc;
        }
      }
      dvec3 mean = sum / double(N);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(mean[k] / c.c[k], 1, 1e-2) << "kind " << kind << " P " << P;
      EXPECT_NEAR(double(acc) / N, P, 0.01);
      // Fixed range (xi = 1, weight 1): the point lies beyond the range, so it gets nothing.
      bool fixed = slc::rr_accept(1.0f, delta, c.d2, c.ibar);
      EXPECT_FALSE(fixed);
      double fixed_est = fixed ? double(c.c.x) * slc::rr_weight(delta, c.d2, c.ibar, true) : 0;
      EXPECT_LT(fixed_est, 0.9 * c.c.x) << "fixed-range culling should be biased low here";
      // Within the fixed range it is exact (always accepted, weight 1), and so is the roulette.
      float delta_in = float(c.ibar / (2 * c.d2));
      EXPECT_TRUE(slc::rr_accept(1.0f, delta_in, c.d2, c.ibar));
      EXPECT_EQ(slc::rr_weight(delta_in, c.d2, c.ibar, true), 1.f);
      EXPECT_EQ(slc::rr_weight(delta_in, c.d2, c.ibar, false), 1.f);
      ++tested;
    }
  }
  EXPECT_EQ(tested, 8);
}

}  // namespace
