// Beckmann lobes (issue 28): the Beckmann NDF and its Smith masking (slc_math.h) against their
// textbook forms, GLSL equal to C++, the GGX fit the roulette uses non-zero wherever a Beckmann
// VPL has light (the condition of unbiasedness), the VPL sum against an independent quadrature
// of one bounce, every culling backend equal to unculled, and the K-seed mean converging to the
// exact Beckmann sum.
#include "error.h"
#include "frontend.h"
#include "gpu.h"
#include "metrics.h"
#include "slc_math.h"

#include <cstdio>
#include <cstring>
#include <fmt/core.h>
#include <fstream>
#include <glm/gtc/type_ptr.hpp>
#include <memory>

namespace {

using namespace slc;
using namespace slc::test;
using glm::dvec3;
using glm::vec3;
using glm::vec4;

struct Rng {
  uint64_t s;
  explicit Rng(uint64_t seed) : s(seed) {}
  uint64_t next() {  // splitmix64
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull, z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double u() { return double(next() >> 11) * 0x1.0p-53; }
  double log_range(double lo, double hi) { return lo * std::pow(hi / lo, u()); }
  dvec3 unit() {
    double z = 2 * u() - 1, phi = 2 * kPi * u(), r = std::sqrt(std::max(0.0, 1 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }
  template <class T>
  T pick(std::initializer_list<T> l) {
    return l.begin()[next() % l.size()];
  }
};

// Unit vector at cosine C from unit Z.
dvec3 around(dvec3 z, double c, Rng& r) {
  dvec3 x, y;
  orthonormal_basis(z, x, y);
  double phi = 2 * kPi * r.u(), s = std::sqrt(std::max(0.0, 1 - c * c));
  return glm::normalize(s * std::cos(phi) * x + s * std::sin(phi) * y + c * z);
}

// The textbook Beckmann terms [Walter07 eqs. 25, 27 with the exact erf Lambda], in double,
// written out here independently of slc_math.h.
double textbook_d(double cos_h, double alpha) {
  if (cos_h <= 0) return 0;
  double c2 = cos_h * cos_h, tan2 = (1 - c2) / c2;
  return std::exp(-tan2 / (alpha * alpha)) / (kPi * alpha * alpha * c2 * c2);
}
double textbook_blinn_phong_d(double cos_h, double alpha) {
  if (cos_h <= 0) return 0;
  double n = 2 / (alpha * alpha) - 2;
  return (n + 2) / (2 * kPi) * std::pow(cos_h, n);
}
double textbook_ndf_d(int ndf, double cos_h, double alpha) {
  return ndf == SLC_NDF_BLINN_PHONG ? textbook_blinn_phong_d(cos_h, alpha) : textbook_d(cos_h, alpha);
}
double textbook_lambda(double cos_w, double alpha) {
  double sin_w = std::sqrt(std::max(0.0, 1 - cos_w * cos_w));
  if (sin_w == 0) return 0;
  double c = cos_w / (alpha * sin_w);
  return (std::erf(c) - 1) / 2 + std::exp(-c * c) / (2 * c * std::sqrt(kPi));
}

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
  Rng r(28);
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
  Rng r(2017);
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
    Rng keep = r;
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

std::vector<BeckmannOut> evaluate_gpu(const std::vector<BeckmannIn>& in) {
  Device& d = device();
  uint32_t before = *d.validation_messages;
  std::vector<BeckmannOut> out(in.size());
  {
    Pipeline pipe = create_compute_pipeline(d, "beckmann_mirror.comp", sizeof(uint32_t));
    Buffer inputs = create_buffer(d, "beckmann.inputs", in.size() * sizeof(BeckmannIn), true);
    Buffer outputs = create_buffer(d, "beckmann.outputs", in.size() * sizeof(BeckmannOut), true);
    memcpy(inputs.data, in.data(), in.size() * sizeof(BeckmannIn));
    uint32_t count = uint32_t(in.size());
    VkCommandBuffer cmd = begin_commands(d);
    bind(d, cmd, pipe, {inputs, outputs}, &count);
    vkCmdDispatch(cmd, groups(count, SLC_GROUP_1D), 1, 1);
    VkMemoryBarrier2 barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
    barrier.srcStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, barrier.srcAccessMask = VK_ACCESS_2_SHADER_WRITE_BIT;
    barrier.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT, barrier.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
    VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
    dep.memoryBarrierCount = 1, dep.pMemoryBarriers = &barrier;
    vkCmdPipelineBarrier2(cmd, &dep);
    submit_and_wait(d);
    memcpy(out.data(), outputs.data, in.size() * sizeof(BeckmannOut));
  }  // frees the pipeline and buffers before the validation count
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages around beckmann_mirror.comp";
  return out;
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
  Rng r(1957);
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
  std::vector<BeckmannOut> gpu_out = evaluate_gpu(in);
  ASSERT_EQ(gpu_out.size(), in.size());
  size_t failures = 0, compared = 0, decisions = 0;
  double worst = 0;
  Rng jitter(5);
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
    Device& d = device();
    Frontend f = create_frontend(d, scene, s, scene_effects(scene));
    GpuTimer timer = create_timer(d, 64);
    VkCommandBuffer cmd = begin_commands(d);
    timer_reset(cmd, timer);
    record_front(cmd, f, timer);
    submit_and_wait(d);
    std::vector<gpu::Vpl> vpls = read_vpls(f);
    destroy_timer(d, timer);
    destroy_frontend(f);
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
    s.sphere_bounds = c.sphere;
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
    auto reference = create_backend(d, "reference", f.layout, {});
    GpuTimer timer = create_timer(d, 64);
    render_frame(d, f, *reference, timer, false);
    const float* p = static_cast<const float*>(f.indirect.data);
    ref.assign(p, p + size_t(settings.width) * settings.height * 4);
    reference.reset();
    destroy_timer(d, timer);
    destroy_frontend(f);
  }
  Frontend f = create_frontend(d, scene, settings, scene_effects(scene));
  auto backend = create_backend(d, "unculled", f.layout, {});  // every culling backend's image (above)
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
    if (k == 1)
      c.stats =
          count_vpls(static_cast<const uint32_t*>(f.stats.data), img.data(), settings.width, settings.height, f.layout);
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
  backend.reset();
  destroy_timer(d, timer);
  destroy_frontend(f);
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages";
  return c;
}

double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double n = double(x.size()), sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    double a = std::log(x[i]), b = std::log(y[i]);
    sx += a, sy += b, sxx += a * a, sxy += a * b;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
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
