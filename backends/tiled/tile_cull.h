// Tile-vs-volume tests of the tiled backend, in C++: shaders/tiled/tile_cull.glsl mirrors it formula
// for formula (same names, same guards); tests/test_tile_test.cpp holds them conservative on sampled
// points, test_tiled.cpp and test_tile_culling.cpp the GLSL equal to them.
//
// A tile's sub-frustum: the screen rectangle of its pixels, as view-space slopes x/depth and
// y/depth (view space looks down -z, depth = -z), between two view depths. What depends on the
// VPL and the camera only is computed once per VPL and frame (core/vpl_records.h, stored by the
// front end's vpl_bounds.comp), so a tile's corner there costs one multiply-add per axis and term.
#pragma once
#include "config.h"
#include "slc_math.h"
#include "vpl_records.h"

#include <algorithm>
#include <cmath>
#include <glm/glm.hpp>

namespace slc {

// Relative slack of the depth range, of sphere radii and of the unit sphere: the float error of
// the corners and of the stretch, which the volumes' own margins were not sized for.
constexpr float kTileMargin = 1e-4f;

// View-space slopes (x0, x1, y0, y1) of the screen rectangle [lo, hi) (pixel edges, y down).
inline glm::vec4 tile_slopes(glm::uvec2 lo, glm::uvec2 hi, glm::uvec2 screen, glm::vec2 tan_half_fov) {
  glm::vec2 ndc_lo = 2.0f * glm::vec2(lo) / glm::vec2(screen) - 1.0f;
  glm::vec2 ndc_hi = 2.0f * glm::vec2(hi) / glm::vec2(screen) - 1.0f;
  return {ndc_lo.x * tan_half_fov.x, ndc_hi.x * tan_half_fov.x, -ndc_hi.y * tan_half_fov.y, -ndc_lo.y * tan_half_fov.y};
}

// The depth range of a tile's pixels, widened by the margin.
inline glm::vec2 tile_depth_range(float lo, float hi) { return {lo * (1.0f - kTileMargin), hi * (1.0f + kTileMargin)}; }

// A tile's sub-frustum sides: the slopes and the lengths sqrt(1 + s^2) of the side planes'
// normals (1, 0, s), once per tile.
struct TileFrustum {
  glm::vec4 slopes;
  glm::vec4 norms;
};

inline TileFrustum tile_frustum(glm::vec4 slopes) {
  TileFrustum t;
  t.slopes = slopes;
  t.norms = glm::sqrt(1.0f + slopes * slopes);
  return t;
}

// Sphere (view-space centre C, radius R) vs sub-frustum: the four side planes through the eye,
// near and far, and Arvo's sphere-box test against the sub-frustum's view-space AABB. Each test
// alone is conservative; together they reject both the box's corners and the planes' wedges.
inline bool sphere_vs_frustum(glm::vec3 c, float radius, const TileFrustum& t, glm::vec2 depth) {
  float r = radius * (1.0f + kTileMargin);
  float d = -c.z;
  glm::vec4 s = t.slopes;
  if (d + r < depth.x || d - r > depth.y) return false;
  if (c.x - s.x * d < -r * t.norms.x) return false;
  if (s.y * d - c.x < -r * t.norms.y) return false;
  if (c.y - s.z * d < -r * t.norms.z) return false;
  if (s.w * d - c.y < -r * t.norms.w) return false;
  glm::vec3 lo(std::min(s.x * depth.x, s.x * depth.y), std::min(s.z * depth.x, s.z * depth.y), -depth.y);
  glm::vec3 hi(std::max(s.y * depth.x, s.y * depth.y), std::max(s.w * depth.x, s.w * depth.y), -depth.x);
  glm::vec3 e = glm::max(lo - c, 0.0f) + glm::max(c - hi, 0.0f);
  return glm::dot(e, e) <= r * r;
}

// An ellipsoid's reach along the view depth from its centre: its support along z (see below).
inline float ellipsoid_depth_reach(glm::vec4 view_axis, glm::vec4 view_minor) {
  return std::sqrt(view_axis.w + view_axis.z * view_axis.z + view_minor.z * view_minor.z);
}

// The ellipsoid (view-space centre C, VIEW_AXIS and VIEW_MINOR as stored) against the sub-frustum's
// six planes. Its support along a plane's normal n, how far it reaches past the plane through its
// centre, is sqrt(c^2 |n|^2 + (n.u)^2 + (n.v)^2) (u, v the two axes): in unit-sphere space the plane
// is a plane at distance (n.c + offset) / support from the origin, so each plane's test is exact
// (planes stay planes under the stretch). The side normals (1, 0, s) have |n| = norms, near and far
// (0, 0, 1).
inline bool ellipsoid_vs_planes(glm::vec3 c, glm::vec4 view_axis, glm::vec4 view_minor, const TileFrustum& t,
                                glm::vec2 depth) {
  float m = 1.0f + kTileMargin, d = -c.z;
  glm::vec3 u(view_axis), v(view_minor);
  glm::vec4 s = t.slopes;
  float hz = m * ellipsoid_depth_reach(view_axis, view_minor);
  if (d + hz < depth.x || d - hz > depth.y) return false;
  glm::vec4 nu = glm::vec4(u.x, u.x, u.y, u.y) + s * u.z, nv = glm::vec4(v.x, v.x, v.y, v.y) + s * v.z;  // up to sign
  glm::vec4 h = m * glm::sqrt(view_axis.w * t.norms * t.norms + nu * nu + nv * nv);
  if (c.x - s.x * d < -h.x) return false;
  if (s.y * d - c.x < -h.y) return false;
  if (c.y - s.z * d < -h.z) return false;
  if (s.w * d - c.y < -h.w) return false;
  return true;
}

// Is part of the sub-frustum in front of the VPL's tangent plane PLANE? n.p is linear, so its
// largest value over the sub-frustum is at a corner depth (x, y, -1): per term the larger slope,
// then the larger depth. A NaN plane (degenerate normal) keeps the VPL.
inline bool tangent_plane_vs_frustum(glm::vec4 plane, glm::vec4 s, glm::vec2 depth) {
  float e = std::max(plane.x * s.x, plane.x * s.y) + std::max(plane.y * s.z, plane.y * s.w) - plane.z;
  float reach = std::max(depth.x * e, depth.y * e);
  return !(reach + plane.w < -kTileMargin * (std::abs(reach) + std::abs(plane.w)));
}

// The slab of a tile's surface: the range of n.p over the (world-space) pixels of a Half-Z
// range, for one normal n of the tile's (its first pixel's). Every pixel lies in it whatever n
// is, and where the frustum is a thick wedge over a slanted surface a plane makes it thin. A
// volume meets the slab only if its support along n (an ellipsoid's: sqrt(c^2 |n|^2 + (a^2 - c^2)
// (n.e0)^2 + (b^2 - c^2) (n.e1)^2)) reaches the range from its centre. The slack covers the float
// error of n.p and n.c, relative to |n|.|c| and the volume's reach (a pixel in the volume is
// within its radius of the centre).
inline bool volume_vs_slab(const gpu::VplBounds& b, glm::vec3 n, glm::vec2 slab) {
  glm::vec3 c(b.sphere);
  float a2 = b.shape.x * b.shape.x, b2 = b.shape.y * b.shape.y, c2 = b.shape.z * b.shape.z;
  float na = glm::dot(n, glm::vec3(b.axis)), nb = b.axis.w > 0.0f ? glm::dot(n, glm::normalize(glm::vec3(b.m1))) : 0.0f;
  float h = b.axis.w > 0.0f ? std::sqrt(c2 * glm::dot(n, n) + (a2 - c2) * na * na + (b2 - c2) * nb * nb)
                            : b.sphere.w * glm::length(n);
  float s = glm::dot(n, c), slack = kTileMargin * (h + 2.0f * (glm::dot(glm::abs(n), glm::abs(c)) + b.sphere.w));
  return !(s + h + slack < slab.x || s - h - slack > slab.y);
}

// 2.5D culling [Harada12]: a tile's depth range [z_min, z_max] in BINS equal bins, a bit mask of
// the bins holding pixels per sub-frustum; a volume reaches the bins its view-depth extent
// overlaps. Rounding is monotone, so a depth between two others falls in a bin between theirs.
inline float depth_bin_scale(float z_min, float z_max, uint32_t bins) {
  return z_max > z_min ? float(bins) / (z_max - z_min) : 0.0f;
}

inline uint32_t depth_bin(float depth, float z_min, float scale, uint32_t bins) {
  return uint32_t(std::clamp((depth - z_min) * scale, 0.0f, float(bins - 1)));
}

// The bins a volume of view-space centre C and depth support HZ (its reach along view z) overlaps.
inline uint32_t volume_bins(glm::vec3 c, float hz, float z_min, float scale, uint32_t bins) {
  float d = -c.z, slack = kTileMargin * (std::abs(d) + hz);
  uint32_t lo = depth_bin(d - hz - slack, z_min, scale, bins), hi = depth_bin(d + hz + slack, z_min, scale, bins);
  return (2u << hi) - (1u << lo);  // bits lo .. hi; 2u << 31 wraps to 0, as it should
}

// A tile's culling state: its sides, Half-Z's two depth ranges and, with depth bins, each
// range's mask (bins_a, bins_b) over [z_min, z_min + bins / bin_scale], and each range's slab.
struct TileCulling {
  TileFrustum frustum;
  glm::vec2 depth_a, depth_b;
  bool has_b;
  uint32_t bins_a, bins_b;
  float z_min, bin_scale;
  glm::vec3 slab_n;  // the slab's normal, (0, 0, 0): no slab
  glm::vec2 slab_a, slab_b;
};

// The extreme edge directions of the sub-frustum in test space, per axis: a corner is
// eye'' + d (s x'' + t y'' - z'') with s in {x0, x1}, t in {y0, y1} and d > 0, so over the four
// edges the smallest and largest terms separate. Shared by both Half-Z ranges.
struct EdgeBounds {
  glm::vec3 lo, hi;
};

inline EdgeBounds edge_bounds(const TestSpace& s, glm::vec4 slopes) {
  glm::vec3 x0 = slopes.x * s.x, x1 = slopes.y * s.x, y0 = slopes.z * s.y, y1 = slopes.w * s.y;
  return {glm::min(x0, x1) + glm::min(y0, y1) - s.z, glm::max(x0, x1) + glm::max(y0, y1) - s.z};
}

// AABB of the eight corners between view depths DEPTH: per axis the extremes over d of d lo and d hi.
inline void frustum_aabb(glm::vec3 eye, const EdgeBounds& e, glm::vec2 depth, glm::vec3& lo, glm::vec3& hi) {
  lo = eye + glm::min(depth.x * e.lo, depth.y * e.lo);
  hi = eye + glm::max(depth.x * e.hi, depth.y * e.hi);
}

// Arvo's test of the unit sphere against that AABB.
inline bool unit_sphere_vs_frustum(glm::vec3 eye, const EdgeBounds& e, glm::vec2 depth) {
  glm::vec3 lo, hi;
  frustum_aabb(eye, e, depth, lo, hi);
  glm::vec3 d = glm::max(lo, 0.0f) + glm::max(-hi, 0.0f);
  float r = 1.0f + kTileMargin;
  return glm::dot(d, d) <= r * r;
}

// Does the bounding sphere S (view_sphere) meet sub-frustum A (depths DEPTH_A) and, if HAS_B,
// B (DEPTH_B) of tile T. An ellipsoid's hits must then pass its own test (ellipsoid_test).
inline glm::bvec2 sphere_test(glm::vec4 s, const TileFrustum& t, glm::vec2 depth_a, glm::vec2 depth_b, bool has_b) {
  float r = std::abs(s.w);
  return {sphere_vs_frustum(glm::vec3(s), r, t, depth_a), has_b && sphere_vs_frustum(glm::vec3(s), r, t, depth_b)};
}

inline glm::bvec2 ellipsoid_test(const gpu::VplBounds& b, glm::bvec2 hit, glm::vec4 slopes, glm::vec2 depth_a,
                                 glm::vec2 depth_b) {
  TestSpace s = stored_test_space(b);
  EdgeBounds e = edge_bounds(s, slopes);
  return {hit.x && unit_sphere_vs_frustum(s.eye, e, depth_a), hit.y && unit_sphere_vs_frustum(s.eye, e, depth_b)};
}

// Candidate SPHERE (view_sphere) with record B against tile T, as tile_cull.comp runs it: the
// sphere, then the TESTS (SLC_TILE_TEST_*) where it hit, the depth bins last if BINS > 0.
inline glm::bvec2 candidate_test(glm::vec4 sphere, const gpu::VplBounds& b, const TileCulling& t, uint32_t tests,
                                 uint32_t bins) {
  if (sphere.w == 0.0f) return glm::bvec2(false);  // radius 0: the VPL reaches nothing
  glm::bvec2 hit = sphere_test(sphere, t.frustum, t.depth_a, t.depth_b, t.has_b);
  if (!(hit.x || hit.y)) return hit;
  glm::vec3 c(sphere);
  bool ellipsoid = sphere.w < 0.0f;
  if (ellipsoid && (tests & SLC_TILE_TEST_PLANES))
    hit = glm::bvec2(hit.x && ellipsoid_vs_planes(c, b.view_axis, b.view_minor, t.frustum, t.depth_a),
                     hit.y && ellipsoid_vs_planes(c, b.view_axis, b.view_minor, t.frustum, t.depth_b));
  if (ellipsoid && (tests & SLC_TILE_TEST_AABB) && (hit.x || hit.y))
    hit = ellipsoid_test(b, hit, t.frustum.slopes, t.depth_a, t.depth_b);
  if ((tests & SLC_TILE_TEST_TANGENT) && (hit.x || hit.y))
    hit = glm::bvec2(hit.x && tangent_plane_vs_frustum(b.view_plane, t.frustum.slopes, t.depth_a),
                     hit.y && tangent_plane_vs_frustum(b.view_plane, t.frustum.slopes, t.depth_b));
  if ((tests & SLC_TILE_TEST_SLAB) && (hit.x || hit.y))
    hit = glm::bvec2(hit.x && volume_vs_slab(b, t.slab_n, t.slab_a), hit.y && volume_vs_slab(b, t.slab_n, t.slab_b));
  if (bins > 0 && (hit.x || hit.y)) {
    float hz = ellipsoid ? (1.0f + kTileMargin) * ellipsoid_depth_reach(b.view_axis, b.view_minor)
                         : std::abs(sphere.w) * (1.0f + kTileMargin);
    uint32_t reach = volume_bins(c, hz, t.z_min, t.bin_scale, bins);
    hit = glm::bvec2(hit.x && (reach & t.bins_a) != 0u, hit.y && (reach & t.bins_b) != 0u);
  }
  return hit;
}

// The whole test of a VPL against a tile without depth bins: B carries its per-frame records
// (with_test_space, with_view_planes).
inline glm::bvec2 tile_test(const gpu::VplBounds& b, const glm::mat4& view, const TileFrustum& t, glm::vec2 depth_a,
                            glm::vec2 depth_b, bool has_b, uint32_t tests) {
  TileCulling c{t, depth_a, depth_b, has_b, 0u, 0u, 0.0f, 0.0f, glm::vec3(0.0f), glm::vec2(0.0f), glm::vec2(0.0f)};
  return candidate_test(view_sphere(b, view), b, c, tests, 0);
}

}  // namespace slc
