// Random tiles and the points of their sub-frustums and of culling volumes, for the CPU tests of
// tiled culling's tile tests (test_tile_test); no device.
#pragma once
#include "rng.h"
#include "tiled/tile_cull.h"

#include <glm/gtc/matrix_transform.hpp>
#include <vector>

namespace slc::test {

// Every tile test after the sphere's, together.
const uint32_t kAllTileTests = SLC_TILE_TEST_AABB | SLC_TILE_TEST_PLANES | SLC_TILE_TEST_TANGENT | SLC_TILE_TEST_SLAB;

// A random camera and tile: a screen rectangle and two depth ranges (Half-Z's A and B) whose
// union spans up to DEPTH_RATIO times its near depth.
struct Tile {
  glm::mat4 view;
  glm::vec3 eye;
  glm::vec4 slopes;
  glm::vec2 depth[2];  // exact pixel depths, before tile_depth_range
};

inline Tile random_tile(Rng& r, double depth_ratio) {
  Tile t;
  t.eye = glm::vec3(r.range(-3, 3), r.range(-3, 3), r.range(-3, 3));
  glm::vec3 target = t.eye + glm::vec3(r.unit());
  glm::vec3 up = std::abs(glm::normalize(target - t.eye).y) < 0.99f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
  t.view = glm::lookAt(t.eye, target, up);
  glm::uvec2 screen(uint32_t(r.range(32, 2000)), uint32_t(r.range(32, 1200)));
  float tan_y = float(r.range(0.1, 1.5));
  glm::vec2 tan(tan_y * float(screen.x) / float(screen.y), tan_y);
  glm::uvec2 size(uint32_t(r.log_range(1, 400)), uint32_t(r.log_range(1, 400)));
  size = glm::min(size, screen);
  glm::uvec2 lo(uint32_t(r.u() * (screen.x - size.x + 1)), uint32_t(r.u() * (screen.y - size.y + 1)));
  t.slopes = tile_slopes(lo, lo + size, screen, tan);
  float d0 = float(r.log_range(1e-3, 10)), d1 = d0 * float(1 + r.log_range(1e-5, depth_ratio - 1));
  float split = float(r.range(d0, d1)), gap = float(r.range(0, 1)) * (d1 - split);
  t.depth[0] = {d0, split}, t.depth[1] = {split + gap, d1};
  return t;
}

inline glm::dvec3 to_view(const Tile& t, glm::vec3 p) {
  return glm::dvec3(glm::dmat4(t.view) * glm::dvec4(glm::dvec3(p), 1));
}

// A world point inside the (exact) sub-frustum of T between depths D.
inline glm::vec3 point_in_frustum(Rng& r, const Tile& t, glm::vec2 d) {
  double depth = r.range(d.x, d.y);
  glm::dvec3 v(r.range(t.slopes.x, t.slopes.y) * depth, r.range(t.slopes.z, t.slopes.w) * depth, -depth);
  return glm::vec3(glm::inverse(glm::dmat4(t.view)) * glm::dvec4(v, 1));
}

inline bool in_frustum(const Tile& t, glm::vec2 d, glm::vec3 p) {
  glm::dvec3 v = to_view(t, p);
  double depth = -v.z;
  return depth >= d.x && depth <= d.y && v.x >= t.slopes.x * depth && v.x <= t.slopes.y * depth &&
         v.y >= t.slopes.z * depth && v.y <= t.slopes.w * depth;
}

// Is P in the volume B, in double precision from its rows and centre, as the tile tests bound it.
// inside_bounds (float) cancels m.p against the stored offset m.w: for a needle far from the origin
// that errs by |m| |p| eps, more than the unit sphere itself once 1/b is ~1e9 at |p| ~3, and so
// witnesses points far outside (TileCull.RotationTightens met three such in 20000 pairs).
inline bool inside_volume(const gpu::VplBounds& b, glm::vec3 p) {
  glm::dvec3 d = glm::dvec3(p) - glm::dvec3(glm::vec3(b.sphere));
  if (!(b.axis.w > 0)) return glm::dot(d, d) <= double(b.sphere.w) * double(b.sphere.w);
  glm::dvec3 q(glm::dot(glm::dvec3(glm::vec3(b.m0)), d), glm::dot(glm::dvec3(glm::vec3(b.m1)), d),
               glm::dot(glm::dvec3(glm::vec3(b.m2)), d));
  return glm::dot(q, q) <= 1.0;
}

// A point of the volume: p = centre + sum u_i s_i^2 m_i inverts the stretch (rows m_i = r_i / s_i).
inline glm::vec3 point_in_volume(Rng& r, const gpu::VplBounds& b) {
  glm::dvec3 u = r.ball(), c(glm::vec3(b.sphere));
  if (!(b.axis.w > 0)) return glm::vec3(c + double(b.sphere.w) * u);
  double a = b.shape.x, s = b.shape.y, t = b.shape.z;
  return glm::vec3(c + u.x * a * a * glm::dvec3(glm::vec3(b.m0)) + u.y * s * s * glm::dvec3(glm::vec3(b.m1)) +
                   u.z * t * t * glm::dvec3(glm::vec3(b.m2)));
}

}  // namespace slc::test
