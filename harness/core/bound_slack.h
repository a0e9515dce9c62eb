// Where a culling volume's slack comes from: points sampled uniformly in a VPL's volume (with
// Fmax = 1, the paper's) and tested against each step from it to the exact acceptance region,
// d < l(w). The steps nest, and each one's share of the volume is the slack it accounts for:
// - glossy: the Fresnel bound Fmax (fresnel_flux_bar) shrinks the spheroid; the tangent plane
//   clips it (in_front_of_vpl); the narrowing out of the plane of incidence (ggx_out_of_plane_scale)
//   makes it vpl_bounds' ellipsoid; then the exact D(h) in place of D(cos(theta / 2)) [Jakob14], the
//   exact G2(wi, w) in place of G1(wi), the exact Fresnel in place of Fmax: the accepted region;
// - diffuse: the tangent plane clips the sphere; the rest is the sphere's own slack.
// The receiver's term (its cosine and BRDF) is not a property of the volume (a point has no
// normal), so it does not appear here: culling with it needs the receivers' normals.
#pragma once
#include <cstdint>
#include <nlohmann/json.hpp>

namespace slc {

struct SlackCase {
  int kind;          // SLC_KIND_DIFFUSE or SLC_KIND_GLOSSY
  double alpha;      // GGX alpha of a glossy lobe, in (0, 1]
  double incidence;  // theta_i: angle of wi from the normal, degrees in [0, 90)
  double f0;         // Schlick's F0 of a glossy lobe (grey), in [0, 1]
};

// Shares of the paper's volume (they add to 1), each with the number of its sampled points.
struct SlackShares {
  int64_t samples = 0;
  int64_t fresnel_bound = 0;  // outside the volume with Fmax (glossy)
  int64_t behind = 0;         // behind the VPL's tangent plane
  int64_t out_of_plane = 0;   // outside the ellipsoid narrowed out of the plane of incidence (glossy)
  int64_t ndf = 0;            // outside the exact-D region (glossy)
  int64_t masking = 0;        // outside the exact-G2 region (glossy)
  int64_t fresnel = 0;        // outside the exact-Fresnel region (glossy)
  int64_t sphere = 0;         // outside the accepted region, in front of the plane (diffuse)
  int64_t accepted = 0;       // accepted: the exact region
  int64_t out_of_order = 0;   // points in a step but not in the one before (0: the steps nest)
};

SlackShares bound_slack(const SlackCase& c, int64_t samples, uint64_t seed);

// The shares as JSON: the case, the samples, each share with its 95 % binomial interval.
nlohmann::json bound_slack_json(const SlackCase& c, const SlackShares& s);

}  // namespace slc
