// Tile-vs-volume tests of the tiled backend, in C++: shaders/tile_cull.glsl mirrors it formula
// for formula (same names, same guards); tests/test_tiled.cpp holds them conservative and equal.
//
// A tile's sub-frustum: the screen rectangle of its pixels, as view-space slopes x/depth and
// y/depth (view space looks down -z, depth = -z), between two view depths.
#pragma once
#include "config.h"
#include "slc_math.h"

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

// The sub-frustum's four edges in world space: eye + depth * dirs[k], dirs at unit view depth.
struct TileRays {
  glm::vec3 eye;
  glm::vec3 dirs[4];
  glm::vec4 slopes;
};

// Row I of the view rotation is world-space camera axis I (x right, y up, z backwards).
inline glm::vec3 view_axis(const glm::mat4& view, int i) { return {view[0][i], view[1][i], view[2][i]}; }

inline TileRays tile_rays(const glm::mat4& view, glm::vec3 eye, glm::vec4 slopes) {
  glm::vec3 x = view_axis(view, 0), y = view_axis(view, 1), z = view_axis(view, 2);
  TileRays r;
  r.eye = eye;
  r.slopes = slopes;
  r.dirs[0] = slopes.x * x + slopes.z * y - z;
  r.dirs[1] = slopes.y * x + slopes.z * y - z;
  r.dirs[2] = slopes.x * x + slopes.w * y - z;
  r.dirs[3] = slopes.y * x + slopes.w * y - z;
  return r;
}

// Sphere (view-space centre C, radius R) vs sub-frustum: the four side planes through the eye,
// near and far, and Arvo's sphere-box test against the sub-frustum's view-space AABB. Each test
// alone is conservative; together they reject both the box's corners and the planes' wedges.
inline bool sphere_vs_frustum(glm::vec3 c, float radius, glm::vec4 slopes, glm::vec2 depth) {
  float r = radius * (1.0f + kTileMargin);
  float d = -c.z;
  if (d + r < depth.x || d - r > depth.y) return false;
  // Side plane x = s depth has the unit normal (1, 0, s) / sqrt(1 + s^2).
  if (c.x - slopes.x * d < -r * std::sqrt(1.0f + slopes.x * slopes.x)) return false;
  if (slopes.y * d - c.x < -r * std::sqrt(1.0f + slopes.y * slopes.y)) return false;
  if (c.y - slopes.z * d < -r * std::sqrt(1.0f + slopes.z * slopes.z)) return false;
  if (slopes.w * d - c.y < -r * std::sqrt(1.0f + slopes.w * slopes.w)) return false;
  glm::vec3 lo(std::min(slopes.x * depth.x, slopes.x * depth.y), std::min(slopes.z * depth.x, slopes.z * depth.y), -depth.y);
  glm::vec3 hi(std::max(slopes.y * depth.x, slopes.y * depth.y), std::max(slopes.w * depth.x, slopes.w * depth.y), -depth.x);
  glm::vec3 e = glm::max(lo - c, 0.0f) + glm::max(c - hi, 0.0f);
  return glm::dot(e, e) <= r * r;
}

// The test space of a spheroid: the rotation Q (applied as v * Q) that takes the stretched far
// plane's normal to z. The stretch is p' = M (p - centre) with M = diag(1/a, 1/b, 1/b) R^T, so
// a normal n maps to M^-T n = diag(a, b, b) R^T n = (a^2 m0.n, b^2 m1.n, b^2 m2.n). Every tile's
// far plane has the normal FORWARD, so Q depends on the VPL only. Any rotation keeps the test
// conservative (the unit sphere is invariant), so a degenerate normal falls back to Q = I.
inline glm::mat3 far_plane_rotation(const gpu::VplBounds& b, glm::vec3 forward) {
  glm::vec3 n(b.shape.x * b.shape.x * glm::dot(glm::vec3(b.m0), forward),
              b.shape.y * b.shape.y * glm::dot(glm::vec3(b.m1), forward),
              b.shape.y * b.shape.y * glm::dot(glm::vec3(b.m2), forward));
  float len = glm::length(n);
  if (!(len > 0.0f) || std::isinf(len)) return glm::mat3(1.0f);
  n /= len;
  glm::vec3 t, s;
  orthonormal_basis(n, t, s);
  return glm::mat3(t, s, n);
}

// The tile's edges in a spheroid's test space: p'' = (M (p - centre)) * Q.
inline TileRays stretch_rays(const gpu::VplBounds& b, const TileRays& r, const glm::mat3& q) {
  glm::mat3 m = glm::transpose(glm::mat3(glm::vec3(b.m0), glm::vec3(b.m1), glm::vec3(b.m2)));  // rows m0, m1, m2
  TileRays o;
  o.eye = (m * (r.eye - glm::vec3(b.sphere))) * q;
  for (int k = 0; k < 4; ++k) o.dirs[k] = (m * r.dirs[k]) * q;
  o.slopes = r.slopes;
  return o;
}

// AABB of the eight corners of stretched rays S between view depths DEPTH.
inline void frustum_aabb(const TileRays& s, glm::vec2 depth, glm::vec3& lo, glm::vec3& hi) {
  lo = glm::vec3(3.4e38f);
  hi = glm::vec3(-3.4e38f);
  for (int k = 0; k < 4; ++k) {
    glm::vec3 near = s.eye + depth.x * s.dirs[k], far = s.eye + depth.y * s.dirs[k];
    lo = glm::min(lo, glm::min(near, far));
    hi = glm::max(hi, glm::max(near, far));
  }
}

// Arvo's test of the unit sphere against that AABB.
inline bool unit_sphere_vs_frustum(const TileRays& s, glm::vec2 depth) {
  glm::vec3 lo, hi;
  frustum_aabb(s, depth, lo, hi);
  glm::vec3 e = glm::max(lo, 0.0f) + glm::max(-hi, 0.0f);
  float r = 1.0f + kTileMargin;
  return glm::dot(e, e) <= r * r;
}

// Does volume B meet sub-frustum A (depths DEPTH_A) and, if HAS_B, B (DEPTH_B) of the tile's
// rays R. The bounding sphere goes first (cheap); a spheroid must then pass its own test.
inline glm::bvec2 tile_test(const gpu::VplBounds& b, const glm::mat4& view, const TileRays& r, glm::vec2 depth_a,
                            glm::vec2 depth_b, bool has_b) {
  glm::vec3 c = glm::vec3(view * glm::vec4(glm::vec3(b.sphere), 1.0f));
  glm::bvec2 hit(sphere_vs_frustum(c, b.sphere.w, r.slopes, depth_a),
                 has_b && sphere_vs_frustum(c, b.sphere.w, r.slopes, depth_b));
  if (b.axis.w > 0.0f && (hit.x || hit.y)) {
    TileRays s = stretch_rays(b, r, far_plane_rotation(b, -view_axis(view, 2)));
    hit = glm::bvec2(hit.x && unit_sphere_vs_frustum(s, depth_a), hit.y && unit_sphere_vs_frustum(s, depth_b));
  }
  return hit;
}

} // namespace slc
