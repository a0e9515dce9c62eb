// Beckmann lobes on the CPU: the Beckmann NDF and its Smith masking (slc_math.h) against their
// textbook forms, the GGX fit the roulette uses non-zero wherever a Beckmann VPL has light (the
// condition of unbiasedness), and the scene format's "ndf". test_beckmann_gpu.cpp holds the GLSL
// equal to C++, the VPL sum to an independent quadrature of one bounce, every culling backend to
// unculled, and the K-seed mean to the exact Beckmann sum.
#include "error.h"
#include "rng.h"
#include "scene.h"
#include "slc_math.h"
#include "textbook.h"

#include <cstdio>
#include <fstream>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

using namespace slc;
using namespace slc::test;
using glm::dvec3;

// A glossy VPL of NDF at the origin, normal +z, lit from WI.
template <class T>
VplT<T> glossy_vpl(dvec3 wi, double alpha, int ndf, dvec3 flux = dvec3(1), dvec3 f0 = dvec3(0.9)) {
  VplT<T> v;
  v.pos = vec3t<T>(0), v.normal = vec3t<T>(0, 0, 1), v.wi = vec3t<T>(wi), v.flux = vec3t<T>(flux);
  v.f0 = vec3t<T>(f0), v.alpha = T(alpha), v.cos_i = T(wi.z), v.kind = SLC_KIND_GLOSSY, v.ndf = ndf;
  return v;
}

TEST(Beckmann, LambdaIsWalterApproximationOfErfForm) {
  // G1 = 1 / (1 + Lambda) = cos / (cos + cos Lambda): the rational form against the erf form.
  double worst = 0;
  for (double alpha : {1e-3, 0.1, 0.5, 1.0})
    for (int i = 1; i <= 20000; ++i) {
      double cos_w = i / 20000.0;
      double g1 = cos_w / (cos_w + beckmann_cos_lambda(cos_w, alpha));
      double exact = 1 / (1 + textbook_lambda(cos_w, alpha));
      worst = std::max(worst, std::abs(g1 / exact - 1));
      ASSERT_LT(std::abs(g1 / exact - 1), 0.004) << "alpha " << alpha << " cos " << cos_w;
    }
  std::printf("[beckmann] G1 of Walter's rational Lambda vs the erf form: max rel diff %.4f\n", worst);
  // cos Lambda -> alpha / 3.535 at grazing incidence (no division by the vanishing cosine).
  EXPECT_NEAR(beckmann_cos_lambda(0.0, 0.3), 0.3 / 3.535, 1e-12);
  EXPECT_EQ(beckmann_cos_lambda(1.0, 0.3), 0.0);
}

// D is the textbook one, normalized (int D cos dw = 1), and Beckmann's D and Lambda belong
// together: the projected area of the visible microfacets is that of the macro surface (Heitz14
// eq. 18), int G1(wo) max(wo.h, 0) D(h) dw_h = cos_o, G1 = 1 / (1 + Lambda(wo)). (Blinn-Phong
// borrows Beckmann's Lambda [Walter07]: close, not exact, so only its D is checked here.)
TEST(Beckmann, NdfIsNormalizedAndMaskingMatchesIt) {
  for (int ndf : {SLC_NDF_BECKMANN, SLC_NDF_BLINN_PHONG})
    for (double alpha : {1e-3, 0.1, 0.5, 1.0}) {
      // tan(theta_h) = alpha t: the peak's width is resolved at every alpha. Blinn-Phong's D at
      // alpha 1 is 1 / pi up to the horizon: t up to 3000 (theta 89.98 degrees).
      bool beckmann = ndf == SLC_NDF_BECKMANN;
      const int nt = beckmann ? 4000 : 400000, nphi = 256;
      const double t_max = beckmann ? 30 : 3000;
      double norm = 0, projected[3] = {0, 0, 0};
      const double cos_o[3] = {1.0, 0.5, 0.05};
      for (int i = 0; i < nt; ++i) {
        double t = (i + 0.5) * t_max / nt, theta = std::atan(alpha * t);
        double dtheta = alpha / (1 + alpha * alpha * t * t) * (t_max / nt);
        double ch = std::cos(theta), sh = std::sin(theta);
        double sin2 = sh * sh;
        double d = beckmann ? beckmann_d_sin2(sin2, alpha) : blinn_phong_d_sin2(sin2, alpha);
        double want = textbook_ndf_d(ndf, ch, alpha);
        ASSERT_NEAR(d, want, 1e-7 * want + 1e-300) << ndf << " " << alpha << " " << t;
        norm += d * ch * sh * dtheta * 2 * kPi;
        for (int k = 0; k < 3 && beckmann; ++k) {
          double so = std::sqrt(1 - cos_o[k] * cos_o[k]), sum = 0;
          for (int j = 0; j < nphi; ++j) {
            double phi = (j + 0.5) * 2 * kPi / nphi;
            sum += std::max(0.0, so * sh * std::cos(phi) + cos_o[k] * ch);
          }
          projected[k] += d * sum / nphi * 2 * kPi * sh * dtheta;
        }
      }
      EXPECT_NEAR(norm, 1, 1e-4) << "ndf " << ndf << " alpha " << alpha;
      for (int k = 0; k < 3 && beckmann; ++k) {
        double g1 = cos_o[k] / (cos_o[k] + beckmann_cos_lambda(cos_o[k], alpha));
        EXPECT_NEAR(g1 * projected[k] / cos_o[k], 1, 0.004) << "alpha " << alpha << " cos_o " << cos_o[k];
      }
    }
}

// f cos_b multiplied through by the cosines equals the textbook D G2 / (4 cos_a) with the
// height-correlated G2 = 1 / (1 + Lambda_a + Lambda_b), and stays finite at grazing angles.
TEST(Beckmann, FCosIsTextbookAndFinite) {
  SplitMix r(28);
  for (int i = 0; i < 40000; ++i) {
    int ndf = i % 2 ? SLC_NDF_BECKMANN : SLC_NDF_BLINN_PHONG;
    double alpha = r.pick({1e-4, 1e-3, 0.05, 0.3, 1.0});
    double ca = r.pick({1e-6, 1e-3, r.u(), 1.0}), cb = r.pick({1e-6, 1e-3, r.u(), 1.0});
    double ch = r.pick({1.0, 1 - 1e-7, r.u(), std::cos(alpha * r.u())});
    double f = microfacet_f_cos(ndf, ca, cb, ch, alpha);
    ASSERT_TRUE(std::isfinite(f) && f >= 0) << ca << " " << cb << " " << ch << " " << alpha;
    float ff = microfacet_f_cos(ndf, float(ca), float(cb), float(ch), float(alpha));
    ASSERT_TRUE(std::isfinite(ff) && ff >= 0) << ca << " " << cb << " " << ch << " " << alpha;
    double la = beckmann_cos_lambda(ca, alpha) / ca, lb = beckmann_cos_lambda(cb, alpha) / cb;
    double textbook = textbook_ndf_d(ndf, ch, alpha) / (4 * ca * (1 + la + lb));
    ASSERT_NEAR(f, textbook, 1e-6 * textbook + 1e-300) << ca << " " << cb << " " << ch << " " << alpha;
  }
}

// Unbiasedness needs P(z) > 0 wherever c(z) != 0. The roulette's Ibar is that of the GGX lobe
// of the same alpha, bit for bit the GGX VPL's (so its accepted region is the GGX region the
// bounds were derived for), and GGX's tails keep it positive wherever the Beckmann lobe lights a
// receiver: at alpha 1e-4 to 1, grazing incidence and grazing exitance, in float and double.
template <class T>
void expect_fit_positive(int ndf, const char* what) {
  SplitMix r(2017);
  size_t lit = 0, tails = 0;
  double worst_ratio = 0;
  for (int i = 0; i < 200000; ++i) {
    double alpha = r.pick({1e-4, 1e-3, 1e-2, 0.1, 0.5, 1.0});
    double cos_i = r.pick({1e-6, 1e-3, 0.5, 1.0, r.u()});
    dvec3 wi = around(dvec3(0, 0, 1), cos_i, r);
    dvec3 wr = dvec3(-wi.x, -wi.y, wi.z);
    dvec3 u;
    double c = r.u();
    if (c < 0.4)
      u = around(dvec3(0, 0, 1), r.u(), r);
    else if (c < 0.7)
      u = glm::normalize(wr + alpha * r.log_range(1e-2, 30) * r.unit());
    else
      u = around(dvec3(0, 0, 1), r.pick({1e-6, 1e-3, 1e-2}), r);  // grazing exitance
    if (u.z <= 0) continue;
    dvec3 p = r.log_range(1e-2, 10) * u;
    dvec3 nz = around(-u, r.u(), r), wv = around(nz, r.u(), r);
    dvec3 flux(r.log_range(1e-4, 1), r.log_range(1e-4, 1), r.log_range(1e-4, 1));
    dvec3 f0(r.u(), r.u(), r.u());
    int ndf_r = r.pick({SLC_NDF_GGX, SLC_NDF_BECKMANN, SLC_NDF_BLINN_PHONG});
    VplT<T> beck = glossy_vpl<T>(wi, alpha, ndf, flux, f0), ggx = beck;
    ggx.ndf = SLC_NDF_GGX;
    auto args = [&](const VplT<T>& v) {
      return vpl_contribution<T>(v, vec3t<T>(p), vec3t<T>(nz), vec3t<T>(wv), vec3t<T>(0.5), vec3t<T>(0.3),
                                 T(r.pick({1e-3, 0.3})), T(0.01), ndf_r);
    };
    SplitMix keep = r;
    Contribution<T> cb = args(beck);
    r = keep;
    Contribution<T> cg = args(ggx);
    ASSERT_TRUE(std::isfinite(cb.c.x) && std::isfinite(cb.c.y) && std::isfinite(cb.c.z)) << what << " " << i;
    ASSERT_EQ(cb.ibar, cg.ibar) << what << " " << i << ": the roulette must see the GGX fit, bit for bit";
    ASSERT_EQ(cb.d2, cg.d2);
    if (max3(cb.c) > T(0)) {
      ++lit;
      ASSERT_GT(cb.ibar, T(0)) << what << " " << i << ": P = 0 where the Beckmann lobe has light";
      T weight = rr_weight(T(1), cb.d2, cb.ibar, false);
      ASSERT_TRUE(std::isfinite(weight)) << what << " " << i;
      vec3t<T> w = vec3t<T>(p) / std::sqrt(glm::dot(vec3t<T>(p), vec3t<T>(p)));  // as vpl_contribution's
      double exact = max3(vpl_intensity(beck, w));
      worst_ratio = std::max(worst_ratio, exact / double(cb.ibar));
      tails += exact < double(cb.ibar);
    }
  }
  std::printf("[beckmann] %s: %zu lit pairs, the lobe's Ibar / GGX fit's at most %.3f, below it in %zu\n", what, lit,
              worst_ratio, tails);
  EXPECT_GT(lit, 50000u);
  EXPECT_GT(tails, lit / 10) << "the GGX tails must be sampled";
}

TEST(Beckmann, GgxFitIsPositiveWhereverLobeHasLight) {
  expect_fit_positive<double>(SLC_NDF_BECKMANN, "Beckmann, double");
  expect_fit_positive<float>(SLC_NDF_BECKMANN, "Beckmann, float");
  expect_fit_positive<double>(SLC_NDF_BLINN_PHONG, "Blinn-Phong, double");
  expect_fit_positive<float>(SLC_NDF_BLINN_PHONG, "Blinn-Phong, float");
  // The NDFs against GGX at one alpha: Beckmann exceeds its fit by at most 4 / e (at tan = alpha),
  // Blinn-Phong by less (1.44 at alpha 0.2; equal at alpha 1, where both are 1 / pi).
  for (double alpha : {1e-3, 0.2, 1.0}) {
    double worst = 0, worst_bp = 0;
    for (int i = 0; i <= 100000; ++i) {
      double sin2 = std::min(1.0, alpha * alpha * i / 10000.0);
      worst = std::max(worst, beckmann_d_sin2(sin2, alpha) / ggx_d_sin2(sin2, alpha));
      worst_bp = std::max(worst_bp, blinn_phong_d_sin2(sin2, alpha) / ggx_d_sin2(sin2, alpha));
    }
    EXPECT_NEAR(worst, 4 / std::exp(1.0), 2e-3) << "alpha " << alpha;
    EXPECT_LE(worst_bp, 4 / std::exp(1.0) + 2e-3) << "alpha " << alpha;
  }
  EXPECT_NEAR(blinn_phong_d_sin2(0.7, 1.0), 1 / kPi, 1e-15);
}

// ---------------------------------------------------------------------------------------------
// The scene format: "ndf" is "ggx" (default), "beckmann" or "blinn-phong"; anything else names
// the file, field and value.

TEST(Beckmann, SceneReadsNdf) {
  EXPECT_EQ(load_scene("roughness-plane").materials.at(0).ndf, SLC_NDF_GGX);
  EXPECT_EQ(load_scene("roughness-plane-beckmann").materials.at(0).ndf, SLC_NDF_BECKMANN);
  std::ifstream in(SLC_SOURCE_DIR "/scenes/roughness-plane-beckmann.json");
  nlohmann::json j = nlohmann::json::parse(in);
  std::string path = testing::TempDir() + "beckmann-bad-ndf.json";
  j["materials"]["metal"]["ndf"] = "blinn-phong";
  std::ofstream(path) << j.dump(1);
  EXPECT_EQ(load_scene(path).materials.at(0).ndf, SLC_NDF_BLINN_PHONG);
  for (auto [value, part] :
       {std::pair{nlohmann::json("phong"), "\"phong\" must be \"ggx\", \"beckmann\" or \"blinn-phong\""},
        std::pair{nlohmann::json(1), "1 must be a string"}}) {
    j["materials"]["metal"]["ndf"] = value;
    std::ofstream(path) << j.dump(1);
    std::string message = "(no error)";
    try {
      load_scene(path);
    } catch (const Error& e) {
      message = e.what();
    }
    for (std::string want :
         {std::string("beckmann-bad-ndf.json"), std::string("materials.metal.ndf"), std::string(part)})
      EXPECT_NE(message.find(want), std::string::npos) << "\"" << want << "\" not in: " << message;
  }
}

}  // namespace
