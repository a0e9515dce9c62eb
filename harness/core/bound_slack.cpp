#include "bound_slack.h"

#include "slc_math.h"

#include <cmath>
#include <random>

namespace slc {

namespace {

using dvec3 = glm::dvec3;

// A point uniform in the unit ball (rejection from the cube).
dvec3 unit_ball(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  for (;;) {
    dvec3 p(u(rng), u(rng), u(rng));
    if (glm::dot(p, p) <= 1) return p;
  }
}

// Wilson's score interval of K successes in N trials at 95 %: unlike p +- 1.96 sigma it stays in
// [0, 1] and is not empty at K = 0.
std::array<double, 2> wilson95(int64_t k, int64_t n) {
  const double z = 1.959963984540054, p = double(k) / double(n), z2n = z * z / double(n);
  double centre = (p + z2n / 2) / (1 + z2n), half = z / (1 + z2n) * std::sqrt(p * (1 - p) / double(n) + z2n / (4 * n));
  return {std::max(centre - half, 0.0), std::min(centre + half, 1.0)};
}

}  // namespace

// The VPL sits at the origin with normal z and wi in the xz plane; flux 1, delta = xi = 1, so the
// exact test is Ibar(w) > d^2 (rr_accept) and every step compares its own bound of Ibar with d^2.
SlackShares bound_slack(const SlackCase& c, int64_t samples, uint64_t seed) {
  VplT<double> v;
  double ti = c.incidence * kPi / 180;
  v.normal = dvec3(0, 0, 1), v.wi = dvec3(std::sin(ti), 0, std::cos(ti)), v.flux = dvec3(1);
  v.f0 = dvec3(c.f0), v.alpha = c.alpha, v.cos_i = std::cos(ti), v.kind = c.kind, v.ndf = SLC_NDF_GGX;
  std::mt19937_64 rng(seed);
  SlackShares s;
  s.samples = samples;
  if (c.kind == SLC_KIND_DIFFUSE) {
    double range = diffuse_range(1.0, 1.0, 1.0), radius = diffuse_sphere_radius(range);
    dvec3 centre = diffuse_sphere_offset(range) * v.normal;
    for (int64_t i = 0; i < samples; ++i) {
      dvec3 p = centre + radius * unit_ball(rng);
      double d2 = glm::dot(p, p);
      bool front = p.z > 0, accepted = max3(lobe_intensity(v, p / std::sqrt(d2), SLC_NDF_GGX)) > d2;
      s.out_of_order += accepted && !front;
      (!front ? s.behind : !accepted ? s.sphere : s.accepted) += 1;
    }
    return s;
  }
  double g1_cos = ggx_g1_over_cos(v.cos_i, v.alpha), flux_fmax = fresnel_flux_bar(v.flux, v.f0, v.cos_i);
  Spheroid<double> paper = ggx_spheroid(ggx_range(1.0, v.cos_i, v.alpha, 1.0, 1.0), v.alpha);
  Spheroid<double> fmax = ggx_spheroid(ggx_range(flux_fmax, v.cos_i, v.alpha, 1.0, 1.0), v.alpha);
  // t2 across the plane of incidence (y, as wi lies in xz), the ellipsoid's narrowed axis.
  dvec3 axis = mirror_dir(v.wi, v.normal), t2(0, 1, 0), t1 = glm::cross(t2, axis);
  double k = ggx_out_of_plane_scale(1 - v.cos_i * v.cos_i, v.alpha);
  for (int64_t i = 0; i < samples; ++i) {
    dvec3 u = unit_ball(rng);
    dvec3 p = paper.a * (paper.e + u.x) * axis + paper.b * (u.y * t1 + u.z * t2);
    dvec3 e = p - fmax.a * fmax.e * axis;  // from the centre of the volume with Fmax
    double ex = glm::dot(e, axis) / fmax.a, ey = glm::dot(e, t1) / fmax.b, ez = glm::dot(e, t2) / fmax.b;
    bool in_fmax = ex * ex + ey * ey + ez * ez <= 1, in_narrowed = ex * ex + ey * ey + ez * ez / (k * k) <= 1;
    double d2 = glm::dot(p, p);
    dvec3 w = p / std::sqrt(d2), h = glm::normalize(v.wi + w), nxh = glm::cross(v.normal, h);
    double sin2_h = glm::dot(nxh, nxh);
    bool front = p.z > 0;
    bool ndf = flux_fmax * g1_cos / 4 * ggx_d_sin2(sin2_h, v.alpha) > d2;           // G1, Fmax
    bool masking = flux_fmax * ggx_f_cos_sin2(v.cos_i, w.z, sin2_h, v.alpha) > d2;  // Fmax
    bool accepted = max3(lobe_intensity(v, w, SLC_NDF_GGX)) > d2;                   // exact
    s.out_of_order += (accepted && !(front && masking)) || (front && masking && !ndf) ||
                      (front && ndf && !in_narrowed) || (in_narrowed && !in_fmax);
    (!in_fmax       ? s.fresnel_bound
     : !front       ? s.behind
     : !in_narrowed ? s.out_of_plane
     : !ndf         ? s.ndf
     : !masking     ? s.masking
     : !accepted    ? s.fresnel
                    : s.accepted) += 1;
  }
  return s;
}

nlohmann::json bound_slack_json(const SlackCase& c, const SlackShares& s) {
  auto share = [&](int64_t k) {
    return nlohmann::json{{"share", double(k) / double(s.samples)}, {"interval95", wilson95(k, s.samples)}};
  };
  bool glossy = c.kind == SLC_KIND_GLOSSY;
  nlohmann::json shares = {{"behind_tangent_plane", share(s.behind)}, {"accepted", share(s.accepted)}};
  if (glossy) {
    shares["fresnel_bound"] = share(s.fresnel_bound), shares["out_of_plane"] = share(s.out_of_plane);
    shares["ndf"] = share(s.ndf);
    shares["masking"] = share(s.masking), shares["fresnel"] = share(s.fresnel);
  } else {
    shares["sphere"] = share(s.sphere);
  }
  double accepted = std::max(double(s.accepted), 1.0);
  nlohmann::json o = {
      {"kind", glossy ? "glossy" : "diffuse"},
      {"samples", s.samples},
      {"shares", shares},
      // The paper's volume and this project's (Fmax, narrowed, clipped) over the accepted region.
      {"paper_over_accepted", double(s.samples) / accepted},
      {"clipped_over_accepted", double(s.samples - s.fresnel_bound - s.behind - s.out_of_plane) / accepted}};
  if (glossy) o["alpha"] = c.alpha, o["incidence_deg"] = c.incidence, o["f0"] = c.f0;
  return o;
}

}  // namespace slc
