// The stochastic light culling math (ranges, culling volumes, the Russian roulette), in GLSL.
// Mirrors harness/core/slc_math.h formula for formula (same names, same guards);
// tests/test_glsl_mirror.cpp holds them equal.
#ifndef SLC_MATH_GLSL
#define SLC_MATH_GLSL
#include "config.h"

const float PI = 3.14159265358979323846;
const float BOUND_MARGIN = 1e-4;  // relative inflation of every volume: float round-off
// Float slack a relative margin cannot cover (see slc_math.h): angular error of the half vector
// (relative range error DIR_MARGIN / (alpha (cos_i + alpha))), absolute position error
// (POS_MARGIN (max |q| + radius)).
const float DIR_MARGIN = 1e-6;
const float POS_MARGIN = 4e-6;

struct VplData {
  vec3 pos, normal, wi, flux, f0;
  float alpha, cos_i;
  int kind;
  int ndf;  // of a glossy lobe
};

VplData unpack_vpl(Vpl v) {
  VplData o;
  o.pos = v.pos.xyz; o.normal = v.normal.xyz; o.wi = v.wi.xyz; o.flux = v.flux.xyz; o.f0 = v.f0.xyz;
  o.alpha = v.normal.w; o.cos_i = v.wi.w; o.kind = int(v.pos.w); o.ndf = int(v.f0.w);
  return o;
}

// PCG hash (Jarzynski & Olano, JCGT 2020): a counter-based generator, so xi_j needs no state.
uint pcg_hash(uint v) {
  uint state = v * 747796405u + 2891336453u;
  uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}

// xi_j in (0, 1]: 24 random bits, +1 so that xi is never 0 (range to infinity).
float vpl_xi(uint seed, uint j) {
  return float((pcg_hash(j ^ pcg_hash(seed)) >> 8u) + 1u) * (1.0 / 16777216.0);
}

float safe_sqrt(float x) { return sqrt(max(x, 0.0)); }
float max3(vec3 v) { return max(v.x, max(v.y, v.z)); }
// A VPL whose flux has a NaN or infinite channel carries no light: it contributes 0 and reaches
// nothing. Tested per channel, since max() may drop a NaN.
bool finite_flux(vec3 f) { return !any(isnan(f)) && !any(isinf(f)); }

// GGX normal distribution D(h) from cos(h, n) [Walter07]; the denominator floor guards alpha -> 0.
// k = a^2 + (1 - a^2) sin^2 with sin^2 = (1 - cos)(1 + cos) >= 0: no cancellation, k >= a^2.
// ggx_d_sin2 takes sin^2(h, n) = |n x h|^2 directly: precise near the peak, unlike a cosine.
float ggx_d_sin2(float sin2_h, float alpha) {
  float a2 = alpha * alpha;
  float k = a2 + (1.0 - a2) * sin2_h;
  return a2 / (PI * max(k * k, 1e-30));
}
float ggx_d(float cos_h, float alpha) {
  return ggx_d_sin2(max((1.0 - cos_h) * (1.0 + cos_h), 0.0), alpha);
}

// G1(wi) / cos_i in the form that stays finite at grazing incidence.
float ggx_g1_over_cos(float cos_i, float alpha) {
  float a2 = alpha * alpha;
  return 2.0 / (cos_i + safe_sqrt(a2 + (1.0 - a2) * cos_i * cos_i));
}

// f * cos_b without Fresnel = D * G2 / (4 cos_a), G2 the height-correlated Smith term.
float ggx_f_cos_sin2(float cos_a, float cos_b, float sin2_h, float alpha) {
  float a2 = alpha * alpha;
  float la = cos_a * safe_sqrt(cos_b * cos_b * (1.0 - a2) + a2);
  float lb = cos_b * safe_sqrt(cos_a * cos_a * (1.0 - a2) + a2);
  return ggx_d_sin2(sin2_h, alpha) * cos_b / (2.0 * max(la + lb, 1e-30));
}
float ggx_f_cos(float cos_a, float cos_b, float cos_h, float alpha) {
  return ggx_f_cos_sin2(cos_a, cos_b, max((1.0 - cos_h) * (1.0 + cos_h), 0.0), alpha);
}

// Beckmann NDF [Walter07 eq. 25] from sin^2(h, n); cos^2 floored at 1e-3, where exp has
// underflowed to 0 for every alpha <= 1 (no 0 / 0 at grazing h).
float beckmann_d_sin2(float sin2_h, float alpha) {
  float a2 = alpha * alpha;
  float cos2 = max(1.0 - sin2_h, 1e-3);
  return exp(-sin2_h / (cos2 * a2)) / (PI * a2 * cos2 * cos2);
}

// cos(w, n) Lambda(w) of Beckmann's Smith masking, Walter07's rational approximation (eq. 27) of
// Lambda(c), c = 1 / (alpha tan), multiplied through by cos = c alpha sin (see slc_math.h).
float beckmann_cos_lambda(float cos_w, float alpha) {
  float as = alpha * safe_sqrt((1.0 - cos_w) * (1.0 + cos_w));
  if (!(cos_w < 1.6 * as)) return 0.0;
  float c = cos_w / as;
  return as * (1.0 - 1.259 * c + 0.396 * c * c) / (3.535 + 2.181 * c);
}

// Blinn-Phong through its GGX equivalent [Walter07 sec. 5.2]: n = 2 / alpha^2 - 2,
// D = cos^n / (pi alpha^2) = exp((1 / alpha^2 - 1) log(1 - sin^2)) / (pi alpha^2), log(1 - s) by
// its series below s = 1e-2 (GLSL has no log1p) and floored at s = 1 (see slc_math.h).
float log_one_minus(float s) {
  return s < 1e-2 ? -s * (1.0 + s * (0.5 + s * (1.0 / 3.0 + s * 0.25))) : log(max(1.0 - s, 1e-30));
}
float blinn_phong_d_sin2(float sin2_h, float alpha) {
  float a2 = alpha * alpha;
  return exp((1.0 / a2 - 1.0) * log_one_minus(sin2_h)) / (PI * a2);
}

// Beckmann's height-correlated G2 multiplied through by cos_a cos_b (positive as cos_a -> 0).
float beckmann_g2_denominator(float cos_a, float cos_b, float alpha) {
  return cos_a * cos_b + cos_b * beckmann_cos_lambda(cos_a, alpha) + cos_a * beckmann_cos_lambda(cos_b, alpha);
}

// f * cos_b without Fresnel of Beckmann and Blinn-Phong = D G2 / (4 cos_a): finite as cos_a -> 0.
float beckmann_f_cos_sin2(float cos_a, float cos_b, float sin2_h, float alpha) {
  return beckmann_d_sin2(sin2_h, alpha) * cos_b / (4.0 * max(beckmann_g2_denominator(cos_a, cos_b, alpha), 1e-30));
}
float blinn_phong_f_cos_sin2(float cos_a, float cos_b, float sin2_h, float alpha) {
  return blinn_phong_d_sin2(sin2_h, alpha) * cos_b / (4.0 * max(beckmann_g2_denominator(cos_a, cos_b, alpha), 1e-30));
}

// f * cos_b without Fresnel of a lobe with normal distribution NDF (SLC_NDF_*).
float microfacet_f_cos_sin2(int ndf, float cos_a, float cos_b, float sin2_h, float alpha) {
  return ndf == SLC_NDF_BECKMANN      ? beckmann_f_cos_sin2(cos_a, cos_b, sin2_h, alpha)
         : ndf == SLC_NDF_BLINN_PHONG ? blinn_phong_f_cos_sin2(cos_a, cos_b, sin2_h, alpha)
                                      : ggx_f_cos_sin2(cos_a, cos_b, sin2_h, alpha);
}
float microfacet_f_cos(int ndf, float cos_a, float cos_b, float cos_h, float alpha) {
  return ndf == SLC_NDF_GGX ? ggx_f_cos(cos_a, cos_b, cos_h, alpha)
                            : microfacet_f_cos_sin2(ndf, cos_a, cos_b, max((1.0 - cos_h) * (1.0 + cos_h), 0.0), alpha);
}

vec3 fresnel_schlick(vec3 f0, float cos_d) {
  float m = clamp(1.0 - cos_d, 0.0, 1.0);
  return f0 + (vec3(1.0) - f0) * (m * m * m * m * m);
}

// Radiant intensity of the VPL towards unit w, I(w) = Phi f(wi, w) max(n.w, 0), of a glossy lobe
// with normal distribution NDF: the VPL's own (vpl_intensity) or its GGX fit (the roulette's).
vec3 lobe_intensity(VplData v, vec3 w, int ndf) {
  float cos_o = dot(v.normal, w);
  if (!(cos_o > 0.0) || !finite_flux(v.flux)) return vec3(0.0);
  if (v.kind == SLC_KIND_DIFFUSE) return v.flux * (cos_o / PI);
  // alpha floored as in vpl_bounds; D from sin^2(h, n) = |n x h|^2 (see ggx_d_sin2).
  vec3 h = normalize(v.wi + w);
  vec3 nxh = cross(v.normal, h);
  vec3 f = fresnel_schlick(v.f0, dot(v.wi, h));
  float alpha = max(v.alpha, SLC_ALPHA_MIN);
  return v.flux * f * microfacet_f_cos_sin2(ndf, v.cos_i, cos_o, dot(nxh, nxh), alpha);
}
vec3 vpl_intensity(VplData v, vec3 w) { return lobe_intensity(v, w, v.ndf); }

// Receiver BRDF times cos towards the VPL: kd / pi cos_l + Schlick * the NDF's microfacet lobe.
vec3 surface_f_cos(vec3 n, vec3 l, vec3 v, vec3 kd, vec3 f0, float alpha, int ndf) {
  float cos_l = dot(n, l);
  if (!(cos_l > 0.0)) return vec3(0.0);
  vec3 result = kd * (cos_l / PI);
  float cos_v = dot(n, v);
  if (max3(f0) > 0.0 && cos_v > 0.0) {
    vec3 h = normalize(l + v);
    result += fresnel_schlick(f0, dot(v, h)) * microfacet_f_cos(ndf, cos_v, cos_l, dot(n, h), alpha);
  }
  return result;
}
// slc_math.h's default argument: a GGX receiver.
vec3 surface_f_cos(vec3 n, vec3 l, vec3 v, vec3 kd, vec3 f0, float alpha) {
  return surface_f_cos(n, l, v, kd, f0, alpha, SLC_NDF_GGX);
}

// Unculled contribution c(z), with d^2 clamped at dmin^2, at a receiver whose glossy lobe has
// normal distribution NDF, and Ibar(w) for the RR test: that of the VPL's GGX fit (the GGX lobe of
// the same alpha, see slc_math.h), so the roulette and the bounds see a GGX VPL and only c is exact.
struct Contribution {
  vec3 c;
  float d2, ibar;
};

Contribution vpl_contribution(VplData v, vec3 p, vec3 n, vec3 wv, vec3 kd, vec3 f0, float alpha,
                              float dmin, int ndf) {
  vec3 dv = p - v.pos;
  float len2 = dot(dv, dv);
  vec3 w = len2 > 0.0 ? dv / sqrt(len2) : v.normal;
  vec3 i = vpl_intensity(v, w);
  float d2 = max(len2, dmin * dmin);
  Contribution o;
  o.c = surface_f_cos(n, -w, wv, kd, f0, alpha, ndf) * i / d2;
  o.d2 = d2; o.ibar = v.ndf == SLC_NDF_GGX ? max3(i) : max3(lobe_intensity(v, w, SLC_NDF_GGX));
  return o;
}
// slc_math.h's default argument: a GGX receiver.
Contribution vpl_contribution(VplData v, vec3 p, vec3 n, vec3 wv, vec3 kd, vec3 f0, float alpha,
                              float dmin) {
  return vpl_contribution(v, p, n, wv, kd, f0, alpha, dmin, SLC_NDF_GGX);
}

// Russian roulette: survive iff xi delta d^2 < Ibar; the fixed-range mode passes xi = 1.
bool rr_accept(float xi, float delta, float d2, float ibar) { return xi * delta * d2 < ibar; }

float rr_weight(float delta, float d2, float ibar, bool fixed_range) {
  return fixed_range ? 1.0 : max(1.0, delta * d2 / ibar);
}

// c~(z) = c(z) / P(z) when the RR test passes, else 0.
vec3 rr_estimate(Contribution c, float xi, float delta, bool fixed_range, out bool accepted) {
  accepted = rr_accept(xi, delta, c.d2, c.ibar);
  return accepted ? c.c * rr_weight(delta, c.d2, c.ibar, fixed_range) : vec3(0.0);
}

float diffuse_range(float flux_bar, float delta, float xi) { return sqrt(flux_bar / (PI * delta * xi)); }
float diffuse_sphere_offset(float range) { return 0.43869133765083085 * range; }
float diffuse_sphere_radius(float range) { return 0.62040323940139973 * range; }

// Phibar Fmax of a glossy VPL: flux F at the largest half angle its lobe reaches (see slc_math.h).
float fresnel_flux_bar(vec3 flux, vec3 f0, float cos_i) {
  float sin_i = safe_sqrt((1.0 - cos_i) * (1.0 + cos_i));
  float cos_d = max(safe_sqrt((1.0 - sin_i) / 2.0) - 1e-3, 0.0);
  return max3(flux * max(fresnel_schlick(f0, cos_d), f0));
}

float ggx_range(float flux_bar, float cos_i, float alpha, float delta, float xi) {
  return sqrt(flux_bar * ggx_g1_over_cos(cos_i, alpha) / (4.0 * PI * alpha * alpha * delta * xi));
}

struct Spheroid {
  float a, b, e;
};
Spheroid ggx_spheroid(float range, float alpha) {
  float a2 = alpha * alpha;
  Spheroid s;
  s.a = range * (1.0 + a2) / 2.0;
  s.b = range * alpha;
  s.e = (1.0 - a2) / (1.0 + a2);
  return s;
}

// Out-of-plane semi-axis factor: 1 / sqrt(1 + e sin_i^2), e the eccentricity. See slc_math.h.
float ggx_out_of_plane_scale(float sin2_i, float alpha) {
  float a2 = alpha * alpha;
  return 1.0 / sqrt(1.0 + (1.0 - a2) / (1.0 + a2) * sin2_i);
}

vec3 mirror_dir(vec3 wi, vec3 n) { return 2.0 * dot(n, wi) * n - wi; }

void orthonormal_basis(vec3 z, out vec3 x, out vec3 y) {
  float sign_z = z.z >= 0.0 ? 1.0 : -1.0;
  float a = -1.0 / (sign_z + z.z);
  float b = z.x * z.y * a;
  x = vec3(1.0 + sign_z * z.x * z.x * a, sign_z * b, -sign_z * z.x);
  y = vec3(b, sign_z + z.y * z.y * a, -z.y);
}

VplBounds vpl_bounds(VplData v, float xi, float delta, float scene_extent, uint bounds) {
  VplBounds o;
  o.sphere = vec4(0.0); o.axis = vec4(0.0); o.shape = vec4(0.0);
  o.m0 = vec4(0.0); o.m1 = vec4(0.0); o.m2 = vec4(0.0);
  o.test_eye = vec4(0.0); o.test_x = vec4(0.0); o.test_y = vec4(0.0); o.test_z = vec4(0.0);
  float flux_bar = max3(v.flux);
  if (!(flux_bar > 0.0) || !finite_flux(v.flux)) return o;
  float m = 1.0 + BOUND_MARGIN;
  vec3 apos = abs(v.pos);
  float pos_mag = max3(apos);
  vec3 centre = v.pos;
  float radius = scene_extent;
  if (v.kind == SLC_KIND_DIFFUSE) {
    float range = diffuse_range(flux_bar, delta, xi);
    if (diffuse_sphere_radius(range) < scene_extent) {
      centre = v.pos + diffuse_sphere_offset(range) * v.normal;
      radius = diffuse_sphere_radius(range);
    }
  } else {
    float alpha = max(v.alpha, SLC_ALPHA_MIN);
    float range = ggx_range(fresnel_flux_bar(v.flux, v.f0, v.cos_i), v.cos_i, alpha, delta, xi);
    // Sphere of radius r around q; a NaN range (degenerate cos_i) gives the scene ball.
    radius = range < scene_extent ? range : scene_extent;
    // The spheroid absorbs the half vector's float error: DIR_MARGIN / (alpha (cos_i + alpha)).
    Spheroid s = ggx_spheroid(range * (1.0 + DIR_MARGIN / (alpha * (v.cos_i + alpha))), alpha);
    // t2: the plane of incidence's normal (|axis x n| = sin_i), t1 the minor axis in it.
    vec3 axis = mirror_dir(v.wi, v.normal), t1, t2 = cross(axis, v.normal);
    float sin2_i = dot(t2, t2);
    float k = bounds == SLC_BOUNDS_ELLIPSOID ? ggx_out_of_plane_scale(sin2_i, alpha) : 1.0;
    // Absolute slack: scaling by 1 + eps / c about the centre contains the eps-neighbourhood.
    float f = m + POS_MARGIN * (pos_mag + s.a) / (k * s.b);
    float a = s.a * f, b = s.b * f, c = k * s.b * f;
    if (bounds != SLC_BOUNDS_SPHERE && a * b * c < scene_extent * scene_extent * scene_extent && c > 1e-30) {
      if (sin2_i > 0.0) {
        t2 /= sqrt(sin2_i), t1 = cross(t2, axis);
      } else {
        orthonormal_basis(axis, t1, t2);
      }
      centre = v.pos + s.a * s.e * axis;
      vec3 r0 = axis / a, r1 = t1 / b, r2 = t2 / c;
      o.axis = vec4(axis, 1.0);
      o.shape = vec4(a, b, c, 0.0);
      o.m0 = vec4(r0, -dot(r0, centre));
      o.m1 = vec4(r1, -dot(r1, centre));
      o.m2 = vec4(r2, -dot(r2, centre));
      o.sphere = vec4(centre, a);
      return o;
    }
  }
  float r = radius * m + POS_MARGIN * (pos_mag + radius);
  o.sphere = vec4(centre, r);
  o.shape = vec4(r, r, r, 0.0);
  return o;
}

// Spot light falloff: 1 inside the beam, linear in the angle down to 0 at the cutoff.
float spot_falloff(float cos_theta, float beam, float cutoff) {
  float theta = acos(clamp(cos_theta, -1.0, 1.0));
  return clamp((cutoff - theta) / max(cutoff - beam, 1e-6), 0.0, 1.0);
}

// Is P in front of the VPL's surface (POS, NORMAL), where alone its lobe emits? See slc_math.h.
bool in_front_of_vpl(vec3 pos, vec3 normal, vec3 p) {
  vec3 dv = p - pos;
  float l1 = abs(dv.x) + abs(dv.y) + abs(dv.z);
  return !(dot(normal, dv) < -1e-5 * l1) || l1 < 1e-18;
}

bool inside_bounds(VplBounds b, vec3 p) {
  if (b.axis.w > 0.0) {
    vec3 q = vec3(dot(b.m0.xyz, p) + b.m0.w, dot(b.m1.xyz, p) + b.m1.w, dot(b.m2.xyz, p) + b.m2.w);
    return dot(q, q) <= 1.0;
  }
  vec3 d = p - b.sphere.xyz;
  return dot(d, d) <= b.sphere.w * b.sphere.w;
}

#endif
