// The stochastic light culling math (ranges, culling volumes, the Russian roulette), in C++.
// shaders/slc_math.glsl mirrors it formula for formula (same names, same guards);
// tests/test_glsl_mirror.cpp holds them equal.
// Templated on the scalar so the CPU oracle can run in double and the mirror test in float.
#pragma once
#include "config.h"
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <glm/glm.hpp>

namespace slc {

constexpr double kPi = 3.14159265358979323846;
constexpr float kBoundMargin = 1e-4f;  // relative inflation of every volume: float round-off
// Float slack of the exact test that a relative margin cannot cover:
// - kDirMargin: angular error (radians, ~8 ulps) of the float direction w = normalize(p - q);
//   through h = normalize(wi + w) and a GGX lobe of width alpha it becomes a relative range
//   error of up to kDirMargin / (alpha (cos_i + alpha)): 1% at alpha 1e-4, x2 at alpha 1e-3
//   with cos_i 1e-6 (wi + w cancels at grazing incidence).
// - kPosMargin: absolute error of float positions and of the float volume test relative to the
//   coordinates' magnitude (~32 ulps): every volume grows by kPosMargin (|q|_max + radius).
constexpr float kDirMargin = 1e-6f;
constexpr float kPosMargin = 4e-6f;

template <class T>
using vec3t = glm::vec<3, T>;

template <class T>
struct VplT {
  vec3t<T> pos, normal, wi, flux, f0;
  T alpha = 1, cos_i = 1;
  int kind = SLC_KIND_DIFFUSE;
  int ndf = SLC_NDF_GGX;  // of a glossy lobe
};

template <class T>
VplT<T> unpack_vpl(const gpu::Vpl& v) {
  VplT<T> o;
  o.pos = vec3t<T>(glm::vec3(v.pos)), o.normal = vec3t<T>(glm::vec3(v.normal));
  o.wi = vec3t<T>(glm::vec3(v.wi)), o.flux = vec3t<T>(glm::vec3(v.flux));
  o.f0 = vec3t<T>(glm::vec3(v.f0));
  o.alpha = T(v.normal.w), o.cos_i = T(v.wi.w), o.kind = int(v.pos.w), o.ndf = int(v.f0.w);
  return o;
}

// PCG hash (Jarzynski & Olano, JCGT 2020): a counter-based generator, so xi_j needs no state.
inline uint32_t pcg_hash(uint32_t v) {
  uint32_t state = v * 747796405u + 2891336453u;
  uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

// xi_j in (0, 1]: 24 random bits, +1 so that xi is never 0 (range to infinity).
inline float vpl_xi(uint32_t seed, uint32_t j) {
  return float((pcg_hash(j ^ pcg_hash(seed)) >> 8u) + 1u) * (1.0f / 16777216.0f);
}

template <class T>
T safe_sqrt(T x) {
  return std::sqrt(std::max(x, T(0)));
}
template <class T>
T max3(vec3t<T> v) {
  return std::max(v.x, std::max(v.y, v.z));
}
// A VPL whose flux has a NaN or infinite channel (degenerate geometry) carries no light: it
// contributes 0 and reaches nothing. Tested per channel, since max3 may drop a NaN (GLSL's does).
template <class T>
bool finite_flux(vec3t<T> f) {
  return std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z);
}

// GGX normal distribution D(h) from cos(h, n) [Walter07]; the denominator floor guards alpha -> 0.
// k = cos^2 (a^2 - 1) + 1 = a^2 + (1 - a^2) sin^2, with sin^2 = (1 - cos)(1 + cos) >= 0: the
// naive form cancels near cos = 1 (float: a^2 - 1 == -1 for alpha 1e-4, so k = 0 and D = 3e21),
// this one keeps k >= a^2, so D <= 1 / (pi a^2) as the bounds assume.
// ggx_d_sin2 takes sin^2(h, n) directly: near the peak a float cosine resolves sin^2 only to
// ~1e-7, which is 10% of alpha^2 at alpha 1e-3; |n x h|^2 keeps its relative precision.
template <class T>
T ggx_d_sin2(T sin2_h, T alpha) {
  T a2 = alpha * alpha;
  T k = a2 + (T(1) - a2) * sin2_h;
  return a2 / (T(kPi) * std::max(k * k, T(1e-30)));
}
template <class T>
T ggx_d(T cos_h, T alpha) {
  return ggx_d_sin2(std::max((T(1) - cos_h) * (T(1) + cos_h), T(0)), alpha);
}

// G1(wi) / cos_i with Lambda = (-1 + sqrt(1 + a^2 tan^2)) / 2, multiplied through by cos_i:
// finite at grazing incidence, so never form G1 and divide by a vanishing cosine.
template <class T>
T ggx_g1_over_cos(T cos_i, T alpha) {
  T a2 = alpha * alpha;
  return T(2) / (cos_i + safe_sqrt(a2 + (T(1) - a2) * cos_i * cos_i));
}

// f * cos_b without Fresnel = D * G2 / (4 cos_a), G2 the height-correlated Smith term:
// G2 / (4 cos_a cos_b) * cos_b = cos_b / (2 (cos_a sqrt(c_b^2 (1-a^2) + a^2) + cos_b sqrt(c_a^2 (1-a^2) + a^2))).
// For cos_b > 0 the denominator is at least 2 cos_b alpha: finite as cos_a -> 0.
template <class T>
T ggx_f_cos_sin2(T cos_a, T cos_b, T sin2_h, T alpha) {
  T a2 = alpha * alpha;
  T la = cos_a * safe_sqrt(cos_b * cos_b * (T(1) - a2) + a2);
  T lb = cos_b * safe_sqrt(cos_a * cos_a * (T(1) - a2) + a2);
  return ggx_d_sin2(sin2_h, alpha) * cos_b / (T(2) * std::max(la + lb, T(1e-30)));
}
template <class T>
T ggx_f_cos(T cos_a, T cos_b, T cos_h, T alpha) {
  return ggx_f_cos_sin2(cos_a, cos_b, std::max((T(1) - cos_h) * (T(1) + cos_h), T(0)), alpha);
}

// Beckmann NDF [Walter07 eq. 25]: D = exp(-tan^2 / a^2) / (pi a^2 cos^4), tan^2 = sin^2 / cos^2,
// from sin^2(h, n) as ggx_d_sin2 (precise near the peak). cos^2 is floored at 1e-3: below it
// tan^2 / a^2 > 999 for every alpha <= 1, so exp underflows to 0 (float and double) and D -> 0
// towards grazing h, where the unfloored form would give 0 / 0.
template <class T>
T beckmann_d_sin2(T sin2_h, T alpha) {
  T a2 = alpha * alpha;
  T cos2 = std::max(T(1) - sin2_h, T(1e-3));
  return std::exp(-sin2_h / (cos2 * a2)) / (T(kPi) * a2 * cos2 * cos2);
}

// cos(w, n) Lambda(w) of Beckmann's Smith masking, with Walter07's rational approximation (eq. 27)
// of Lambda(c) = (erf(c) - 1) / 2 + exp(-c^2) / (2 c sqrt(pi)), c = 1 / (alpha tan):
//   Lambda ~ (1 - 1.259 c + 0.396 c^2) / (3.535 c + 2.181 c^2) for c < 1.6, else 0.
// Chosen over the erf form because GLSL has no erf (the mirror would need a second
// approximation, of erf, to be one formula in both languages) and it is what pbrt-v3 uses; its G1
// is within 0.4% of the erf form's (tests/test_beckmann.cpp). Times cos = c alpha sin, the
// 1 / c cancels: alpha sin (1 - 1.259 c + 0.396 c^2) / (3.535 + 2.181 c), finite at grazing
// incidence (c -> 0) as ggx_g1_over_cos is.
template <class T>
T beckmann_cos_lambda(T cos_w, T alpha) {
  T as = alpha * safe_sqrt((T(1) - cos_w) * (T(1) + cos_w));
  if (!(cos_w < T(1.6) * as)) return T(0);  // c >= 1.6, and the normal itself (sin 0)
  T c = cos_w / as;
  return as * (T(1) - T(1.259) * c + T(0.396) * c * c) / (T(3.535) + T(2.181) * c);
}

// Blinn-Phong through its GGX equivalent [Walter07 sec. 5.2]: exponent n = 2 / alpha^2 - 2, so
// D = (n + 2) / (2 pi) cos^n = cos^n / (pi alpha^2), the peak of GGX and Beckmann at the same
// alpha; Walter07 gives it Beckmann's masking at that alpha (exact for neither, close for small
// alpha, where the lobes agree). cos^n = exp((1 / alpha^2 - 1) log(1 - sin^2)) with n up to 2e8:
// log(1 - s) by its series below s = 1e-2 (float's 1 - s drops s's digits, GLSL has no log1p;
// the first term left out is s^5 / 5, 2e-9 of the sum), floored at log(1e-30) at s = 1 so that
// alpha = 1 (n = 0) gives D = 1 / pi, not 0 * -inf.
template <class T>
T log_one_minus(T s) {
  return s < T(1e-2) ? -s * (T(1) + s * (T(0.5) + s * (T(1) / T(3) + s * T(0.25))))
                     : std::log(std::max(T(1) - s, T(1e-30)));
}
template <class T>
T blinn_phong_d_sin2(T sin2_h, T alpha) {
  T a2 = alpha * alpha;
  return std::exp((T(1) / a2 - T(1)) * log_one_minus(sin2_h)) / (T(kPi) * a2);
}

// The height-correlated G2 = 1 / (1 + Lambda_a + Lambda_b) of Beckmann's masking, multiplied
// through by cos_a cos_b: cos_a cos_b + cos_b cos_a Lambda_a + cos_a cos_b Lambda_b, which stays
// positive as cos_a -> 0 (cos_a Lambda_a -> alpha / 3.535).
template <class T>
T beckmann_g2_denominator(T cos_a, T cos_b, T alpha) {
  return cos_a * cos_b + cos_b * beckmann_cos_lambda(cos_a, alpha) + cos_a * beckmann_cos_lambda(cos_b, alpha);
}

// f * cos_b without Fresnel of Beckmann and Blinn-Phong = D * G2 / (4 cos_a), G2
// height-correlated as ggx_f_cos_sin2's: D cos_b / (4 beckmann_g2_denominator), finite as cos_a -> 0.
template <class T>
T beckmann_f_cos_sin2(T cos_a, T cos_b, T sin2_h, T alpha) {
  return beckmann_d_sin2(sin2_h, alpha) * cos_b /
         (T(4) * std::max(beckmann_g2_denominator(cos_a, cos_b, alpha), T(1e-30)));
}
template <class T>
T blinn_phong_f_cos_sin2(T cos_a, T cos_b, T sin2_h, T alpha) {
  return blinn_phong_d_sin2(sin2_h, alpha) * cos_b /
         (T(4) * std::max(beckmann_g2_denominator(cos_a, cos_b, alpha), T(1e-30)));
}

// f * cos_b without Fresnel of a lobe with normal distribution NDF (SLC_NDF_*).
template <class T>
T microfacet_f_cos_sin2(int ndf, T cos_a, T cos_b, T sin2_h, T alpha) {
  return ndf == SLC_NDF_BECKMANN      ? beckmann_f_cos_sin2(cos_a, cos_b, sin2_h, alpha)
         : ndf == SLC_NDF_BLINN_PHONG ? blinn_phong_f_cos_sin2(cos_a, cos_b, sin2_h, alpha)
                                      : ggx_f_cos_sin2(cos_a, cos_b, sin2_h, alpha);
}
template <class T>
T microfacet_f_cos(int ndf, T cos_a, T cos_b, T cos_h, T alpha) {
  return ndf == SLC_NDF_GGX
             ? ggx_f_cos(cos_a, cos_b, cos_h, alpha)
             : microfacet_f_cos_sin2(ndf, cos_a, cos_b, std::max((T(1) - cos_h) * (T(1) + cos_h), T(0)), alpha);
}

template <class T>
vec3t<T> fresnel_schlick(vec3t<T> f0, T cos_d) {
  T m = std::clamp(T(1) - cos_d, T(0), T(1));
  return f0 + (vec3t<T>(1) - f0) * (m * m * m * m * m);
}

// Radiant intensity of the VPL towards unit w, I(w) = Phi f(wi, w) max(n.w, 0), of a glossy lobe
// with normal distribution NDF: vpl_intensity passes the VPL's own, vpl_contribution's roulette
// its GGX fit. alpha is floored as in vpl_bounds (a smaller alpha would peak above the bound), and
// D takes sin^2(h, n) = |n x h|^2, precise near the peak (see ggx_d_sin2).
template <class T>
vec3t<T> lobe_intensity(const VplT<T>& v, vec3t<T> w, int ndf) {
  T cos_o = glm::dot(v.normal, w);
  if (!(cos_o > T(0)) || !finite_flux(v.flux)) return vec3t<T>(0);
  if (v.kind == SLC_KIND_DIFFUSE) return v.flux * (cos_o / T(kPi));
  vec3t<T> h = glm::normalize(v.wi + w);
  vec3t<T> nxh = glm::cross(v.normal, h);
  vec3t<T> f = fresnel_schlick(v.f0, glm::dot(v.wi, h));
  T alpha = std::max(v.alpha, T(SLC_ALPHA_MIN));
  return v.flux * f * microfacet_f_cos_sin2(ndf, v.cos_i, cos_o, glm::dot(nxh, nxh), alpha);
}
template <class T>
vec3t<T> vpl_intensity(const VplT<T>& v, vec3t<T> w) {
  return lobe_intensity(v, w, v.ndf);
}

// Receiver BRDF times cos towards the VPL: kd / pi cos_l + Schlick * the NDF's microfacet lobe.
template <class T>
vec3t<T> surface_f_cos(vec3t<T> n, vec3t<T> l, vec3t<T> v, vec3t<T> kd, vec3t<T> f0, T alpha, int ndf = SLC_NDF_GGX) {
  T cos_l = glm::dot(n, l);
  if (!(cos_l > T(0))) return vec3t<T>(0);
  vec3t<T> result = kd * (cos_l / T(kPi));
  T cos_v = glm::dot(n, v);
  if (max3(f0) > T(0) && cos_v > T(0)) {
    vec3t<T> h = glm::normalize(l + v);
    result += fresnel_schlick(f0, glm::dot(v, h)) * microfacet_f_cos(ndf, cos_v, cos_l, glm::dot(n, h), alpha);
  }
  return result;
}

// Unculled contribution c(z) of a VPL, with d^2 clamped at dmin^2, at a receiver whose glossy
// lobe has normal distribution NDF. Also returns the squared distance and Ibar(w) (max over RGB:
// the conservative scalar) for the RR test.
//
// Ibar is that of the VPL's GGX fit, not of its own lobe: the roulette and the bounds
// (vpl_bounds, which knows GGX only) then see a GGX VPL, and only c is exact. The fit of a
// Beckmann lobe is the GGX lobe of the same alpha: the alpha_g whose peak D(1) = 1 / (pi alpha_g^2)
// is Beckmann's 1 / (pi alpha^2), which is also the lobe's intensity in the mirror direction at
// normal incidence; Blinn-Phong's alpha is defined by the same peak (blinn_phong_d_sin2). With x = tan^2 / alpha^2 the
// two D are exp(-x) and (1 + x)^-2 times that peak: Beckmann is above the fit by at most 4 / e = 1.47 (at x = 1) and
// below it beyond x = 2.51, GGX's heavier tails. The estimate c / P stays unbiased for any P that is non-zero wherever
// c is: GGX's D >= alpha^2 / pi and its G2 > 0 over the whole upper hemisphere, so the fit's Ibar > 0 wherever the
// Beckmann lobe has light (tests/test_beckmann.cpp). The cost is variance: where the fit is below the lobe, P is lower
// and the surviving weights larger.
template <class T>
struct Contribution {
  vec3t<T> c;
  T d2, ibar;
};

template <class T>
Contribution<T> vpl_contribution(const VplT<T>& v, vec3t<T> p, vec3t<T> n, vec3t<T> wv, vec3t<T> kd, vec3t<T> f0,
                                 T alpha, T dmin, int ndf = SLC_NDF_GGX) {
  vec3t<T> dv = p - v.pos;
  T len2 = glm::dot(dv, dv);
  // d -> 0: the direction is undefined; take the VPL normal (the receiver's cosine then decides).
  vec3t<T> w = len2 > T(0) ? dv / std::sqrt(len2) : v.normal;
  vec3t<T> i = vpl_intensity(v, w);
  T d2 = std::max(len2, dmin * dmin);
  Contribution<T> o;
  o.c = surface_f_cos(n, -w, wv, kd, f0, alpha, ndf) * i / d2;
  o.d2 = d2, o.ibar = v.ndf == SLC_NDF_GGX ? max3(i) : max3(lobe_intensity(v, w, SLC_NDF_GGX));
  return o;
}

// Russian roulette: survive iff xi < P(z) = min(Ibar / (delta d^2), 1), i.e. xi delta d^2 < Ibar.
// The fixed-range mode passes xi = 1: accept iff d < sqrt(Ibar / delta).
template <class T>
bool rr_accept(T xi, T delta, T d2, T ibar) {
  return xi * delta * d2 < ibar;
}

// 1 / P(z) for survivors (unbiased); the fixed-range mode does not divide.
template <class T>
T rr_weight(T delta, T d2, T ibar, bool fixed_range) {
  return fixed_range ? T(1) : std::max(T(1), delta * d2 / ibar);
}

// c~(z) = c(z) / P(z) when the RR test passes, else 0.
template <class T>
vec3t<T> rr_estimate(const Contribution<T>& c, T xi, T delta, bool fixed_range, bool& accepted) {
  accepted = rr_accept(xi, delta, c.d2, c.ibar);
  return accepted ? c.c * rr_weight(delta, c.d2, c.ibar, fixed_range) : vec3t<T>(0);
}

// Diffuse VPL: accepted region d < R sqrt(cos theta), R = sqrt(Phibar_kd / (pi delta xi)).
// Its tight bounding sphere (touching at theta = 54.74 deg): centre q + 3^(-3/4) R n, radius (4/27)^(1/4) R.
template <class T>
T diffuse_range(T flux_bar, T delta, T xi) {
  return std::sqrt(flux_bar / (T(kPi) * delta * xi));
}
template <class T>
T diffuse_sphere_offset(T range) {
  return T(0.43869133765083085) * range;
}
template <class T>
T diffuse_sphere_radius(T range) {
  return T(0.62040323940139973) * range;
}

// Phibar Fmax of a glossy VPL: the largest channel of flux F over every direction w its lobe
// reaches. w lies above the surface, so angle(wi, w) <= theta_i + pi/2 and the half angle
// theta_d <= theta_i / 2 + pi / 4: cos theta_d >= sqrt((1 - sin_i) / 2) (cos's half-angle formula
// at theta_i + pi/2, whose cosine is -sin_i). Schlick's F is monotone in cos theta_d, so per channel
// its largest value is at that end or at cos theta_d = 1 (F0, for F0 > 1). The 1e-3 below covers
// the float half vector and a cos_i some 1e-6 off dot(n, wi) (sin_i is sqrt(2 (1 - cos_i)) near
// normal incidence); F then grows by under 2 % of its (1 - F0) term. Fmax = 1 at grazing incidence.
template <class T>
T fresnel_flux_bar(vec3t<T> flux, vec3t<T> f0, T cos_i) {
  T sin_i = safe_sqrt((T(1) - cos_i) * (T(1) + cos_i));
  T cos_d = std::max(safe_sqrt((T(1) - sin_i) / T(2)) - T(1e-3), T(0));
  return max3(flux * glm::max(fresnel_schlick(f0, cos_d), f0));
}

// GGX VPL range along the mirror direction: Ibar(w) <= Phibar Fmax G1/(4 cos_i) D(cos(theta/2)),
// with FLUX_BAR = Phibar Fmax, so r = sqrt(Phibar Fmax G1/cos_i / (4 pi alpha^2 delta xi)).
template <class T>
T ggx_range(T flux_bar, T cos_i, T alpha, T delta, T xi) {
  return std::sqrt(flux_bar * ggx_g1_over_cos(cos_i, alpha) / (T(4 * kPi) * alpha * alpha * delta * xi));
}

// The iso-surface of that bound is a prolate spheroid with a focus at q and its major axis along wr.
template <class T>
struct Spheroid {
  T a, b, e;  // semi-major, semi-minor, eccentricity; centre = q + a e wr
};
template <class T>
Spheroid<T> ggx_spheroid(T range, T alpha) {
  T a2 = alpha * alpha;
  Spheroid<T> s;
  s.a = range * (T(1) + a2) / T(2);
  s.b = range * alpha;
  s.e = (T(1) - a2) / (T(1) + a2);
  return s;
}

// The spheroid's out-of-plane semi-axis factor k <= 1. With y the unit normal of the plane of
// incidence, n = z and wi = (sin_i, 0, cos_i), expanding sin^2(h, n) = |(wi + w)_xy|^2 / |wi + w|^2
// and sin^2(theta / 2) = (1 - wr.w) / 2 gives, exactly,
//   sin^2(h, n) - sin^2(theta / 2) = sin_i^2 (w.y)^2 / (2 (1 + wi.w)) >= sin_i^2 (w.y)^2 / 4:
// out of the plane the half vector turns faster than Jakob's theta / 2. Compare radial functions
// from q (the bound is d (alpha^2 + (1 - alpha^2) sin^2 h) < const, the spheroid's with A, B =
// (1 +- alpha^2) / 2 is d (A - B cos theta) < const): scaling the spheroid's y axis by k multiplies
// A's term by sqrt(1 + (1/k^2 - 1)(w.y)^2) <= 1 + (1/k^2 - 1)(w.y)^2 / 2, and the exact D adds
// at least B sin_i^2 (w.y)^2 / 2, so 1/k^2 - 1 = e sin_i^2 (e = B / A the eccentricity) keeps
// the narrowed spheroid around the D bound's region. No smaller k does: both sides meet as w -> wi.
template <class T>
T ggx_out_of_plane_scale(T sin2_i, T alpha) {
  T a2 = alpha * alpha;
  return T(1) / std::sqrt(T(1) + (T(1) - a2) / (T(1) + a2) * sin2_i);
}

template <class T>
vec3t<T> mirror_dir(vec3t<T> wi, vec3t<T> n) {
  return T(2) * glm::dot(n, wi) * n - wi;
}

// Orthonormal basis around unit z [Duff et al. 2017, JCGT]: branchless and continuous.
template <class T>
void orthonormal_basis(vec3t<T> z, vec3t<T>& x, vec3t<T>& y) {
  T sign = z.z >= T(0) ? T(1) : T(-1);
  T a = T(-1) / (sign + z.z);
  T b = z.x * z.y * a;
  x = vec3t<T>(T(1) + sign * z.x * z.x * a, sign * b, -sign * z.x);
  y = vec3t<T>(b, sign + z.y * z.y * a, -z.y);
}

// Culling volume of one VPL: BOUNDS (SLC_BOUNDS_*) says what bounds a glossy one. SCENE_EXTENT
// (the scene's bounding-box diagonal) clamps every volume: no shading point lies farther than that
// from q, so the ball (q, extent) always bounds.
template <class T>
gpu::VplBounds vpl_bounds(const VplT<T>& v, T xi, T delta, T scene_extent, uint32_t bounds) {
  gpu::VplBounds o{};
  T flux_bar = max3(v.flux);
  if (!(flux_bar > T(0)) || !finite_flux(v.flux)) return o;  // reaches nothing
  T m = T(1) + T(kBoundMargin);
  T pos_mag = max3(glm::abs(v.pos));
  vec3t<T> centre = v.pos;
  T radius = scene_extent;
  if (v.kind == SLC_KIND_DIFFUSE) {
    T range = diffuse_range(flux_bar, delta, xi);
    if (diffuse_sphere_radius(range) < scene_extent) {
      centre = v.pos + diffuse_sphere_offset(range) * v.normal;
      radius = diffuse_sphere_radius(range);
    }
  } else {
    T alpha = std::max(v.alpha, T(SLC_ALPHA_MIN));
    T range = ggx_range(fresnel_flux_bar(v.flux, v.f0, v.cos_i), v.cos_i, alpha, delta, xi);
    // The sphere of radius r around q bounds the lobe (float D never exceeds 1 / (pi a^2)); the
    // comparison also sends a NaN range (degenerate cos_i) to the scene ball.
    radius = range < scene_extent ? range : scene_extent;
    // The spheroid follows the lobe's shape, so it must also absorb the float error of the half
    // vector h = normalize(wi + w): relative range error kDirMargin / (alpha (cos_i + alpha)),
    // which grows towards grazing incidence, where wi + w cancels.
    Spheroid<T> s = ggx_spheroid(range * (T(1) + T(kDirMargin) / (alpha * (v.cos_i + alpha))), alpha);
    // t2 is the normal of the plane of incidence (|axis x n| = sin_i), t1 the minor axis in it; at
    // normal incidence, where k = 1, any basis.
    vec3t<T> axis = mirror_dir(v.wi, v.normal), t1, t2 = glm::cross(axis, v.normal);
    T sin2_i = glm::dot(t2, t2);
    T k = bounds == SLC_BOUNDS_ELLIPSOID ? ggx_out_of_plane_scale(sin2_i, alpha) : T(1);
    // Absolute float slack eps: the ellipsoid scaled about its centre by 1 + eps / c contains its
    // eps-neighbourhood (c = k b is its inradius).
    T f = m + T(kPosMargin) * (pos_mag + s.a) / (k * s.b);
    T a = s.a * f, b = s.b * f, c = k * s.b * f;
    if (bounds != SLC_BOUNDS_SPHERE && a * b * c < scene_extent * scene_extent * scene_extent && c > T(1e-30)) {
      // The ellipsoid is smaller than the scene ball: use it. Here r < (2 extent^3 / (alpha^2 k))^(1/3).
      // (c > 1e-30 keeps 1 / c finite when the range underflows; NaN fails every test.)
      if (sin2_i > T(0)) {
        t2 /= std::sqrt(sin2_i), t1 = glm::cross(t2, axis);
      } else {
        orthonormal_basis(axis, t1, t2);
      }
      centre = v.pos + s.a * s.e * axis;
      vec3t<T> r0 = axis / a, r1 = t1 / b, r2 = t2 / c;
      o.axis = glm::vec4(glm::vec3(axis), 1);
      o.shape = glm::vec4(float(a), float(b), float(c), 0);
      o.m0 = glm::vec4(glm::vec3(r0), float(-glm::dot(r0, centre)));
      o.m1 = glm::vec4(glm::vec3(r1), float(-glm::dot(r1, centre)));
      o.m2 = glm::vec4(glm::vec3(r2), float(-glm::dot(r2, centre)));
      o.sphere = glm::vec4(glm::vec3(centre), float(a));
      return o;
    }
  }
  T r = radius * m + T(kPosMargin) * (pos_mag + radius);
  o.sphere = glm::vec4(glm::vec3(centre), float(r));
  o.shape = glm::vec4(float(r), float(r), float(r), 0);
  return o;
}

// Spot light falloff: 1 inside the beam, linear in the angle down to 0 at the cutoff.
template <class T>
T spot_falloff(T cos_theta, T beam, T cutoff) {
  T theta = std::acos(std::clamp(cos_theta, T(-1), T(1)));
  return std::clamp((cutoff - theta) / std::max(cutoff - beam, T(1e-6)), T(0), T(1));
}

// Is P in front of the surface of the VPL at POS with normal NORMAL? Its lobe emits nowhere else
// (I(w) has the factor max(n.w, 0)), so this clips every volume by the tangent plane. The exact
// test's cos_o = n.(dv / |dv|), dv = p - pos, can be positive only where n.dv > -3 ulps |n| |dv|;
// the slack 1e-5 |dv|_1 covers that under any contraction, and a dv too small for |dv|^2 (whose
// exact test takes w = n) passes.
inline bool in_front_of_vpl(glm::vec3 pos, glm::vec3 normal, glm::vec3 p) {
  glm::vec3 dv = p - pos;
  float l1 = std::abs(dv.x) + std::abs(dv.y) + std::abs(dv.z);
  return !(glm::dot(normal, dv) < -1e-5f * l1) || l1 < 1e-18f;
}

// Is P inside the culling volume (the exact point test the bounds must pass).
inline bool inside_bounds(const gpu::VplBounds& b, glm::vec3 p) {
  if (b.axis.w > 0) {
    glm::vec3 q(glm::dot(glm::vec3(b.m0), p) + b.m0.w, glm::dot(glm::vec3(b.m1), p) + b.m1.w,
                glm::dot(glm::vec3(b.m2), p) + b.m2.w);
    return glm::dot(q, q) <= 1.0f;
  }
  glm::vec3 d = p - glm::vec3(b.sphere);
  return glm::dot(d, d) <= b.sphere.w * b.sphere.w;
}

}  // namespace slc
