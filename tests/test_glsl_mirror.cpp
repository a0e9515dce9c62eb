// GLSL equals C++: shaders/tests/math_mirror.comp evaluates every shared function of slc_math.glsl
// on a grid of inputs that holds the hard cases (scenes scaled by 1e-3 and 1e3, alpha 1e-4,
// cos_i 1e-6, zero, NaN and infinite flux, receivers on the VPL, grazing and behind it); the test
// evaluates slc_math.h in float (T = float) on the same records and requires the two to agree and
// to stay finite.
#include "gpu.h"
#include "rng.h"
#include "slc_math.h"

#include <array>
#include <cstdio>
#include <tuple>
#include <limits>
#include <string>
#include <vector>

namespace {

using glm::uvec4;
using glm::vec3;
using glm::vec4;
using VplF = slc::VplT<float>;
using slc::test::around;
using slc::test::SplitMix;

// Same layout as MirrorIn / MirrorOut of shaders/tests/math_mirror.comp (16-byte members only).
struct MirrorIn {
  gpu::Vpl vpl;
  vec4 p;        // receiver position xyz, w dmin
  vec4 n;        // receiver normal xyz, w receiver alpha
  vec4 wv;       // view direction xyz, w scene extent
  vec4 kd;       // receiver albedo rgb, w delta
  vec4 f0;       // receiver F0 rgb, w the glossy volumes (SLC_BOUNDS_*)
  vec4 scalars;  // x cos_h, y cos_b, z cos_d, w spot cos_theta
  vec4 more;     // x xi, y flux_bar of the range helpers, z beam, w cutoff
  vec4 probe;    // second point for inside_bounds
  uvec4 ids;     // x seed, y j
};
struct MirrorOut {
  vec4 o[10];
  gpu::VplBounds bounds;
};
static_assert(sizeof(MirrorIn) == 14 * 16 && sizeof(MirrorOut) == 23 * 16);  // VplBounds: 13 vec4

// The C++ twin of math_mirror.comp's main(), line for line, in T (float: the mirror; double:
// the conditioning estimate below).
template <class T>
MirrorOut evaluate(const MirrorIn& m) {
  using V = slc::vec3t<T>;
  slc::VplT<T> v = slc::unpack_vpl<T>(m.vpl);
  T alpha = m.vpl.normal.w, cos_i = m.vpl.wi.w, xi = m.more.x, delta = m.kd.w, dmin = m.p.w;
  T extent = m.wv.w, amin = T(SLC_ALPHA_MIN);
  uint32_t bounds = uint32_t(m.f0.w);
  V p(vec3(m.p)), n(vec3(m.n)), wv(vec3(m.wv)), kd(vec3(m.kd)), f0(vec3(m.f0));
  auto out = [](V a, T w) { return vec4(glm::vec3(a), float(w)); };
  MirrorOut r{};
  r.o[0] = vec4(slc::vpl_xi(m.ids.x, m.ids.y), float(slc::ggx_d(T(m.scalars.x), alpha)),
                float(slc::ggx_g1_over_cos(cos_i, alpha)),
                float(slc::ggx_f_cos(cos_i, T(m.scalars.y), T(m.scalars.x), alpha)));
  r.o[1] = out(slc::fresnel_schlick(V(vec3(m.vpl.f0)), T(m.scalars.z)),
               slc::spot_falloff(T(m.scalars.w), T(m.more.z), T(m.more.w)));
  V dv = p - v.pos;
  V w = glm::dot(dv, dv) > T(0) ? glm::normalize(dv) : v.normal;
  T flux_bar = m.more.y;
  r.o[2] = out(slc::vpl_intensity(v, w), slc::diffuse_range(flux_bar, delta, xi));
  r.o[3] = out(slc::surface_f_cos(n, -w, wv, kd, f0, T(m.n.w)),
               slc::ggx_range(flux_bar, cos_i, std::max(alpha, amin), delta, xi));
  slc::Contribution<T> c = slc::vpl_contribution(v, p, n, wv, kd, f0, T(m.n.w), dmin);
  r.o[4] = out(c.c, c.d2);
  bool ok, ok_fixed;
  r.o[5] = out(slc::rr_estimate(c, xi, delta, false, ok), c.ibar);
  r.o[6] =
      out(slc::rr_estimate(c, T(1), delta, true, ok_fixed), ok ? slc::rr_weight(delta, c.d2, c.ibar, false) : T(0));
  gpu::VplBounds b = slc::vpl_bounds(v, xi, delta, extent, bounds);
  r.o[7] =
      vec4(float(slc::rr_accept(xi, delta, c.d2, c.ibar)), float(ok_fixed), float(slc::inside_bounds(b, vec3(m.p))),
           float(ok_fixed ? slc::rr_weight(delta, c.d2, c.ibar, true) : T(0)));
  T range = slc::diffuse_range(flux_bar, delta, xi);
  slc::Spheroid<T> s = slc::ggx_spheroid(T(r.o[3].w), std::max(alpha, amin));
  r.o[8] =
      vec4(float(slc::diffuse_sphere_offset(range)), float(slc::diffuse_sphere_radius(range)), float(s.a), float(s.b));
  r.o[9] = vec4(float(s.e), float(slc::inside_bounds(b, vec3(m.probe))), float(ok),
                float(slc::in_front_of_vpl(vec3(m.vpl.pos), vec3(m.vpl.normal), vec3(m.p))));
  r.bounds = b;
  return r;
}

const float kNaN = std::numeric_limits<float>::quiet_NaN(), kInf = std::numeric_limits<float>::infinity();
enum Flux { kNormal, kZero, kNaNFlux, kInfFlux };
enum Receiver { kRandom, kNear, kOnVpl, kGrazing, kMirror, kBehind };

// The grid: scale x kind x alpha x cos_i x xi x flux x receiver, random directions throughout.
std::vector<MirrorIn> make_inputs() {
  SplitMix r(20170628);
  std::vector<MirrorIn> out;
  uint32_t j = 0;
  for (double s : {1e-3, 1.0, 1e3})
    for (int kind : {SLC_KIND_DIFFUSE, SLC_KIND_GLOSSY})
      for (float alpha : {1e-4f, 1e-3f, 0.1f, 1.f})
        for (float cos_i : {1e-6f, 0.5f, 1.f})
          for (int xi_mode = 0; xi_mode < 3; ++xi_mode)
            for (int flux = kNormal; flux <= kInfFlux; ++flux)
              for (int rec = kRandom; rec <= kBehind; ++rec) {
                MirrorIn m{};
                glm::dvec3 q = s * glm::dvec3(2 * r.u() - 1, 2 * r.u() - 1, 2 * r.u() - 1), nq = r.unit();
                glm::dvec3 wi = around(nq, cos_i, r);
                glm::vec3 rgb(float(r.log_range(1e-4, 1)), float(r.log_range(1e-4, 1)), float(r.log_range(1e-4, 1)));
                int channel = int(r.next() % 3);
                if (flux == kZero) rgb = glm::vec3(0);
                if (flux == kNaNFlux) rgb[channel] = kNaN;
                if (flux == kInfFlux) rgb[channel] = kInf;
                glm::vec3 f0 =
                    kind == SLC_KIND_GLOSSY ? glm::vec3(float(r.u()), float(r.u()), float(r.u())) : glm::vec3(0);
                m.vpl.pos = vec4(glm::vec3(q), float(kind));
                m.vpl.normal = vec4(glm::vec3(nq), alpha);
                m.vpl.wi = vec4(glm::vec3(wi), cos_i);
                m.vpl.flux = vec4(rgb, 0);
                m.vpl.f0 = vec4(f0, 0);
                float xi = xi_mode == 0 ? 0x1.0p-24f : xi_mode == 1 ? 1.f : slc::vpl_xi(uint32_t(r.next()), j);
                float delta = float(r.pick({5e-4, 5e-3, 5e-2}) / (s * s));
                float extent = float(2 * std::sqrt(3.0) * s * 1.001);

                // Receiver: direction u from the VPL, distance dist.
                glm::dvec3 wr = glm::dvec3(slc::mirror_dir(glm::vec3(wi), glm::vec3(nq)));
                glm::dvec3 u = r.unit();
                double dist = s * r.log_range(1e-3, 3);
                if (rec == kNear) dist = s * r.log_range(1e-7, 1e-2);  // inside dmin
                if (rec == kMirror) u = glm::normalize(wr + double(alpha) * r.u() * r.unit());
                if (rec == kRandom || rec == kNear) u = around(nq, r.u(), r);  // the lit hemisphere
                glm::dvec3 p = q + dist * u;
                if (rec == kOnVpl) p = q, u = nq;  // d = 0: the contribution takes w = n
                glm::dvec3 nz = around(-u, r.u(), r);
                if (rec == kGrazing) {  // receiver normal perpendicular to the incoming light, to 1e-6
                  glm::dvec3 t = glm::normalize(glm::cross(u, r.unit()));
                  nz = glm::normalize(t - 1e-6 * u);
                }
                if (rec == kBehind) nz = r.unit();  // either side
                glm::dvec3 wv =
                    r.u() < 0.2 ? glm::normalize(glm::cross(nz, r.unit()) + 1e-6 * nz) : around(nz, r.u(), r);
                m.p = vec4(glm::vec3(p), float(0.01 * s));
                m.n = vec4(glm::vec3(nz), r.pick({1e-4f, 1e-3f, 0.1f, 1.f}));
                m.wv = vec4(glm::vec3(wv), extent);
                m.kd = vec4(float(r.u()), float(r.u()), float(r.u()), delta);
                glm::vec3 rf0 = r.u() < 0.5 ? glm::vec3(0) : glm::vec3(float(r.u()), float(r.u()), float(r.u()));
                m.f0 = vec4(rf0, float(r.u() < 0.5   ? SLC_BOUNDS_ELLIPSOID
                                       : r.u() < 0.5 ? SLC_BOUNDS_SPHEROID
                                                     : SLC_BOUNDS_SPHERE));

                // Scalar arguments: the configuration's own cosines, or random ones.
                glm::vec3 w = glm::vec3(u), h = glm::normalize(glm::vec3(wi) + w);
                float cos_h = glm::dot(glm::vec3(nq), h), cos_d = glm::dot(glm::vec3(wi), h);
                if (r.u() < 0.3) cos_h = float(r.pick({1.0, 1 - 1e-7, 1 - 1e-4, 2 * r.u() - 1}));
                if (!std::isfinite(cos_h)) cos_h = 1;
                if (!std::isfinite(cos_d)) cos_d = 1;
                float cos_b = std::max(std::abs(glm::dot(glm::vec3(nq), w)), 1e-6f);  // ggx_f_cos's domain: cos_b > 0
                double beam = r.pick({50.0, 14.0, 30.0}), cutoff = beam + r.pick({10.0, 4.0, 0.0});
                beam *= slc::kPi / 180, cutoff *= slc::kPi / 180;
                float spot = float(r.u() < 0.5 ? 2 * r.u() - 1 : std::cos(cutoff + 0.2 * (r.u() - 0.5)));
                float fbar = slc::max3(rgb);
                m.scalars = vec4(cos_h, cos_b, cos_d, spot);
                m.more = vec4(xi, std::isfinite(fbar) && fbar > 0 ? fbar : 0.f, float(beam), float(cutoff));
                m.ids = uvec4(uint32_t(r.next()), j++, 0, 0);

                // Probe: just inside or outside the C++ volume (1% of its semi-axes).
                gpu::VplBounds b = evaluate<float>(m).bounds;
                glm::vec3 e = glm::vec3(r.unit()) * (r.u() < 0.5 ? 0.99f : 1.01f), c(b.sphere);
                if (b.axis.w > 0) {
                  glm::vec3 t1 = glm::normalize(glm::vec3(b.m1)), t2 = glm::normalize(glm::vec3(b.m2)), axis(b.axis);
                  m.probe = vec4(c + b.shape.x * e.x * axis + b.shape.y * e.y * t1 + b.shape.z * e.z * t2, 0);
                } else {
                  m.probe = vec4(c + b.sphere.w * e, 0);
                }
                out.push_back(m);
              }
  return out;
}

// How far P is inside the volume: 1 on its surface (double, from the float volume).
double level(const gpu::VplBounds& b, glm::vec3 p) {
  glm::dvec3 x(p);
  if (b.axis.w > 0) {
    glm::dvec3 q(glm::dot(glm::dvec3(b.m0), x) + b.m0.w, glm::dot(glm::dvec3(b.m1), x) + b.m1.w,
                 glm::dot(glm::dvec3(b.m2), x) + b.m2.w);
    return glm::dot(q, q);
  }
  glm::dvec3 d = x - glm::dvec3(b.sphere);
  double r2 = double(b.sphere.w) * b.sphere.w;
  return r2 > 0 ? glm::dot(d, d) / r2 : (glm::dot(d, d) > 0 ? 2 : 1);
}

// Conditioning: how far the exact (double) outputs move when the unit vectors and the
// VPL-to-receiver direction carry 8 ulps (2^-20) of error, the size of either side's float
// round-off. The two sides round differently (GLSL may contract a * b + c into an FMA; its
// normalize, dot and cross are not glm's), so where an output amplifies direction errors
// (GGX lobes of alpha 1e-4 through h = normalize(wi + w), grazing cosines near their sign
// change) they may differ by that much and no more. Scalar helpers and bounds get no allowance.
std::array<vec4, 10> conditioning(const MirrorIn& m, SplitMix& r) {
  MirrorOut base = evaluate<double>(m);
  std::array<vec4, 10> tol{};
  float d = glm::length(vec3(m.p) - vec3(m.vpl.pos));
  for (int k = 0; k < 4; ++k) {
    MirrorIn q = m;
    auto jitter = [&](vec4& v, float size) {
      for (int l = 0; l < 3; ++l) v[l] += float(size * 0x1.0p-20 * (2 * r.u() - 1));
    };
    jitter(q.vpl.normal, 1), jitter(q.vpl.wi, 1), jitter(q.n, 1), jitter(q.wv, 1), jitter(q.p, d);
    MirrorOut o = evaluate<double>(q);
    for (int i = 2; i < 7; ++i)
      for (int l = 0; l < 4; ++l) tol[i][l] = std::max(tol[i][l], std::abs(o.o[i][l] - base.o[i][l]));
  }
  // GLSL's acos may be 4096 ulps off (Vulkan's precision of atan, which acos inherits);
  // spot_falloff divides that angle error by cutoff - beam.
  double theta = std::acos(std::clamp(double(m.scalars.w), -1.0, 1.0));
  tol[1][3] = float(4096 * 0x1.0p-23 * std::max(theta, 1e-3) / std::max(double(m.more.w) - m.more.z, 1e-6));
  return tol;
}

struct Stat {
  std::string name;
  double max_rel = 0;                               // max |glsl - c++| / max(|glsl|, |c++|, floor)
  double max_rel_well = 0;                          // the same over well-conditioned values (allowance under 1e-5)
  size_t worst = 0, compared = 0, conditioned = 0;  // conditioned: rel > 1e-5, within the allowance
};

}  // namespace

TEST(GlslMirror, SharedFunctionsAgreeWithCpp) {
  std::vector<MirrorIn> in = make_inputs();
  ASSERT_GE(in.size(), 4000u);
  std::vector<MirrorOut> gpu_out = slc::test::run_mirror<MirrorOut>("math_mirror.comp", in);
  ASSERT_EQ(gpu_out.size(), in.size());

  // Output slots: name, and the absolute floor that a relative difference is taken against.
  // Scalars are relative to their own magnitude (floor 1e-30, or 1e-6 for values in [0, 1]);
  // RGB values to 1e-6 of the vector's largest channel; bound positions to 1e-6 of the
  // coordinate magnitude max|q| + radius (the float slack kPosMargin covers 4x that), and the
  // stretch rows' offsets to 1e-6 of |row| (max|q| + a) (the size of the terms of -dot(row, centre)).
  const char* names[10][4] = {{"vpl_xi", "ggx_d", "ggx_g1_over_cos", "ggx_f_cos"},
                              {"fresnel.r", "fresnel.g", "fresnel.b", "spot_falloff"},
                              {"intensity.r", "intensity.g", "intensity.b", "diffuse_range"},
                              {"surface_f_cos.r", "surface_f_cos.g", "surface_f_cos.b", "ggx_range"},
                              {"c.r", "c.g", "c.b", "d2"},
                              {"estimate.r", "estimate.g", "estimate.b", "ibar"},
                              {"fixed_estimate.r", "fixed_estimate.g", "fixed_estimate.b", "rr_weight"},
                              {"rr_accept", "fixed_accept", "inside_bounds(p)", "rr_weight_fixed"},
                              {"diffuse_sphere_offset", "diffuse_sphere_radius", "spheroid.a", "spheroid.b"},
                              {"spheroid.e", "inside_bounds(probe)", "accepted", "in_front_of_vpl(p)"}};
  const char* bound_names[6] = {"bounds.sphere", "bounds.axis", "bounds.shape", "bounds.m0", "bounds.m1", "bounds.m2"};
  std::vector<Stat> stats;
  auto stat = [&](const std::string& name) -> Stat& {
    for (Stat& s : stats)
      if (s.name == name) return s;
    stats.push_back({name});
    return stats.back();
  };
  const double kTol = 1e-5, kAcceptMargin = 1e-5;
  size_t failures = 0, decision_skips = 0, inside_skips = 0, values = 0;
  auto fail = [&](size_t i, const std::string& what) {
    if (++failures <= 20) ADD_FAILURE() << "input " << i << ": " << what;
  };
  auto compare = [&](size_t i, const std::string& name, float g, float c, double floor, double allowance) {
    ++values;
    if (!std::isfinite(g) || !std::isfinite(c))
      return fail(i, name + " not finite: glsl " + std::to_string(g) + ", c++ " + std::to_string(c));
    double scale = std::max({std::abs(double(g)), std::abs(double(c)), floor});
    double rel = std::abs(double(g) - double(c)) / scale;
    Stat& s = stat(name);
    ++s.compared;
    if (rel > s.max_rel) s.max_rel = rel, s.worst = i;
    if (2 * allowance <= kTol * scale)
      s.max_rel_well = std::max(s.max_rel_well, rel);
    else if (rel > kTol)
      ++s.conditioned;
    if (std::abs(double(g) - double(c)) > kTol * scale + 2 * allowance)
      fail(i, name + ": glsl " + std::to_string(g) + " c++ " + std::to_string(c) + " rel " + std::to_string(rel) +
                  " allowance " + std::to_string(2 * allowance / scale));
  };
  SplitMix jitter(7);

  for (size_t i = 0; i < in.size(); ++i) {
    const MirrorIn& m = in[i];
    MirrorOut c = evaluate<float>(m), g = gpu_out[i];
    std::array<vec4, 10> allow = conditioning(m, jitter);
    if (g.o[0].x != c.o[0].x) fail(i, "vpl_xi differs");

    // Decisions. The RR test may differ only where xi delta d2 is within the margin of ibar:
    // kAcceptMargin relative, or ibar's conditioning allowance where that is larger. Where it
    // differs, the estimates that depend on it are not compared.
    double ibar = c.o[5].w, d2 = c.o[4].w, delta = m.kd.w;
    double margin = std::max(kAcceptMargin * ibar, 2.0 * allow[5].w);
    bool skip[2] = {false, false};
    for (auto [xi, slot, name] : {std::tuple{double(m.more.x), 0, "rr_accept"}, std::tuple{1.0, 1, "fixed_accept"}}) {
      bool differs = g.o[7][slot] != c.o[7][slot] || (slot == 0 && g.o[9].z != c.o[9].z);
      if (!differs) continue;
      if (std::abs(xi * delta * d2 - ibar) <= margin) {
        ++decision_skips, skip[slot] = true;
        continue;
      }
      fail(i, std::string(name) + " differs");
    }
    if (g.o[9].z != g.o[7].x || c.o[9].z != c.o[7].x) fail(i, "rr_estimate's accepted flag differs from rr_accept");

    for (int k = 0; k < 10; ++k) {
      bool rgb = (k >= 1 && k <= 6);
      double vmax = 0;
      for (int l = 0; l < 3; ++l) vmax = std::max({vmax, std::abs(double(g.o[k][l])), std::abs(double(c.o[k][l]))});
      for (int l = 0; l < 4; ++l) {
        if (k == 7 && l < 3) continue;  // decisions: above and below
        if (k == 9 && l > 0) continue;
        if ((k == 5 && l < 3) || (k == 6 && l == 3)) {
          if (skip[0]) continue;
        }
        if ((k == 6 && l < 3) || (k == 7 && l == 3)) {
          if (skip[1]) continue;
        }
        double floor = 1e-30;
        if (rgb && l < 3) floor = std::max(1e-30, 1e-6 * vmax);
        if ((k == 1 && l == 3) || (k == 9 && l == 0)) floor = 1e-6;  // spot falloff, eccentricity: in [0, 1]
        compare(i, names[k][l], g.o[k][l], c.o[k][l], floor, allow[k][l]);
      }
    }
    // Bounds: every field, no allowance.
    const gpu::VplBounds &gb = g.bounds, &cb = c.bounds;
    const vec4* gf = &gb.sphere;
    const vec4* cf = &cb.sphere;
    double pos_mag = slc::max3(glm::abs(vec3(m.vpl.pos))), extent = std::max(cb.sphere.w, cb.shape.x);
    for (int f = 0; f < 6; ++f)
      for (int l = 0; l < 4; ++l) {
        double floor = 1e-30;
        if (f == 0 || f == 2) floor = 1e-6 * (pos_mag + extent);
        if (f == 1) floor = 1e-6;
        if (f >= 3) floor = std::max(1e-30, 1e-6 * glm::length(vec3(cf[f])) * (l == 3 ? pos_mag + extent : 1.0));
        compare(i, std::string(bound_names[f]) + "." + "xyzw"[l], gf[f][l], cf[f][l], floor, 0);
      }
    if (gb.axis.w != cb.axis.w) fail(i, "volume type differs (spheroid vs sphere)");

    // inside_bounds on each side's own volume: may differ only within float slack of the surface,
    // 1e-4 relative plus the cancellation of the offsets (8 ulps of (max|q| + a) / b).
    for (auto [slot, pt] : {std::pair{2, vec3(m.p)}, std::pair{1, vec3(m.probe)}}) {
      float gi = slot == 2 ? g.o[7].z : g.o[9].y, ci = slot == 2 ? c.o[7].z : c.o[9].y;
      if (gi == ci) continue;
      double semi = cb.axis.w > 0 ? cb.shape.z : cb.sphere.w;
      double slack = 1e-4 + 8 * 1.2e-7 * (pos_mag + extent) / std::max(semi, 1e-30);
      if (std::abs(level(cb, pt) - 1) <= slack) {
        ++inside_skips;
        continue;
      }
      fail(i, "inside_bounds differs, level " + std::to_string(level(cb, pt)));
    }
    // in_front_of_vpl: may differ only within its slack of the tangent plane, and holds wherever
    // the RR test accepts (the clip is conservative), on either side.
    if (g.o[9].w != c.o[9].w) {
      glm::dvec3 dv = glm::dvec3(vec3(m.p)) - glm::dvec3(vec3(m.vpl.pos));
      if (std::abs(glm::dot(glm::dvec3(vec3(m.vpl.normal)), dv)) <=
          2e-5 * (std::abs(dv.x) + std::abs(dv.y) + std::abs(dv.z)))
        ++inside_skips;
      else
        fail(i, "in_front_of_vpl differs");
    }
    if ((g.o[9].z == 1 && g.o[9].w == 0) || (c.o[9].z == 1 && c.o[9].w == 0))
      fail(i, "accepted behind the VPL's surface");
  }
  EXPECT_EQ(failures, 0u);
  if (const char* dump = getenv("SLC_MIRROR_DUMP")) {  // debugging aid: SLC_MIRROR_DUMP=i,j,...
    for (const char* q = dump; *q;) {
      size_t i = strtoul(q, const_cast<char**>(&q), 10);
      if (*q == ',') ++q;
      if (i >= in.size()) break;
      MirrorOut c = evaluate<float>(in[i]);
      const vec4* a = &in[i].vpl.pos;
      std::printf("input %zu (case %zu of the grid)\n", i, i);
      for (int k = 0; k < 14; ++k) std::printf("  in[%d] %.9g %.9g %.9g %.9g\n", k, a[k].x, a[k].y, a[k].z, a[k].w);
      for (int k = 0; k < 16; ++k) {
        vec4 x = (&gpu_out[i].o[0])[k], y = (&c.o[0])[k];
        std::printf("  out[%2d] glsl %.9g %.9g %.9g %.9g\n          c++  %.9g %.9g %.9g %.9g\n", k, x.x, x.y, x.z, x.w,
                    y.x, y.y, y.z, y.w);
      }
    }
  }

  double worst = 0;
  std::printf("[mirror] %zu inputs, %zu values compared; decisions within the margin: rr %zu, inside %zu\n", in.size(),
              values, decision_skips, inside_skips);
  double worst_well = 0;
  size_t conditioned = 0;
  for (const Stat& s : stats) {
    std::printf(
        "[mirror] %-24s max rel diff %.3g (input %zu), well-conditioned %.3g, %zu of %zu past 1e-5 within the "
        "allowance\n",
        s.name.c_str(), s.max_rel, s.worst, s.max_rel_well, s.conditioned, s.compared);
    worst = std::max(worst, s.max_rel), worst_well = std::max(worst_well, s.max_rel_well), conditioned += s.conditioned;
  }
  std::printf(
      "[mirror] max rel diff over all outputs: %.3g; well-conditioned: %.3g; %zu values past 1e-5 within the "
      "conditioning allowance\n",
      worst, worst_well, conditioned);
}
