// Tile-vs-volume tests of the tiled backend (method.md, "The three culling backends", 3).
// Mirrors backends/tiled/tile_cull.h formula for formula (same names, same guards);
// tests/test_tiled.cpp holds the C++ version conservative and the two in agreement.
//
// A tile's sub-frustum: the screen rectangle of its pixels, as view-space slopes x/depth and
// y/depth (view space looks down -z, depth = -z), between two view depths.
#ifndef SLC_TILE_CULL_GLSL
#define SLC_TILE_CULL_GLSL
#include "common.glsl"

// Relative slack of the depth range, of sphere radii and of the unit sphere: the float error of
// the corners and of the stretch, which the volumes' own margins were not sized for.
const float TILE_MARGIN = 1e-4;

// View-space slopes (x0, x1, y0, y1) of the screen rectangle [lo, hi) (pixel edges, y down).
vec4 tile_slopes(uvec2 lo, uvec2 hi, uvec2 screen, vec2 tan_half_fov) {
  vec2 ndc_lo = 2.0 * vec2(lo) / vec2(screen) - 1.0, ndc_hi = 2.0 * vec2(hi) / vec2(screen) - 1.0;
  return vec4(ndc_lo.x * tan_half_fov.x, ndc_hi.x * tan_half_fov.x, -ndc_hi.y * tan_half_fov.y,
              -ndc_lo.y * tan_half_fov.y);
}

// The depth range of a tile's pixels, widened by the margin.
vec2 tile_depth_range(float lo, float hi) { return vec2(lo * (1.0 - TILE_MARGIN), hi * (1.0 + TILE_MARGIN)); }

// The sub-frustum's four edges in world space: eye + depth * dirs[k], dirs at unit view depth.
struct TileRays {
  vec3 eye;
  vec3 dirs[4];
  vec4 slopes;
};

// Row I of the view rotation is world-space camera axis I (x right, y up, z backwards).
vec3 view_axis(mat4 view, int i) { return vec3(view[0][i], view[1][i], view[2][i]); }

TileRays tile_rays(mat4 view, vec3 eye, vec4 slopes) {
  vec3 x = view_axis(view, 0), y = view_axis(view, 1), z = view_axis(view, 2);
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
bool sphere_vs_frustum(vec3 c, float radius, vec4 slopes, vec2 depth) {
  float r = radius * (1.0 + TILE_MARGIN);
  float d = -c.z;
  if (d + r < depth.x || d - r > depth.y) return false;
  // Side plane x = s depth has the unit normal (1, 0, s) / sqrt(1 + s^2).
  if (c.x - slopes.x * d < -r * sqrt(1.0 + slopes.x * slopes.x)) return false;
  if (slopes.y * d - c.x < -r * sqrt(1.0 + slopes.y * slopes.y)) return false;
  if (c.y - slopes.z * d < -r * sqrt(1.0 + slopes.z * slopes.z)) return false;
  if (slopes.w * d - c.y < -r * sqrt(1.0 + slopes.w * slopes.w)) return false;
  vec3 lo = vec3(min(slopes.x * depth.x, slopes.x * depth.y), min(slopes.z * depth.x, slopes.z * depth.y), -depth.y);
  vec3 hi = vec3(max(slopes.y * depth.x, slopes.y * depth.y), max(slopes.w * depth.x, slopes.w * depth.y), -depth.x);
  vec3 e = max(lo - c, 0.0) + max(c - hi, 0.0);
  return dot(e, e) <= r * r;
}

// The test space of a spheroid: the rotation Q (applied as v * Q) that takes the stretched far
// plane's normal to z. The stretch is p' = M (p - centre) with M = diag(1/a, 1/b, 1/b) R^T, so
// a normal n maps to M^-T n = diag(a, b, b) R^T n = (a^2 m0.n, b^2 m1.n, b^2 m2.n). Every tile's
// far plane has the normal FORWARD, so Q depends on the VPL only. Any rotation keeps the test
// conservative (the unit sphere is invariant), so a degenerate normal falls back to Q = I.
mat3 far_plane_rotation(VplBounds b, vec3 forward) {
  vec3 n = vec3(b.shape.x * b.shape.x * dot(b.m0.xyz, forward), b.shape.y * b.shape.y * dot(b.m1.xyz, forward),
                b.shape.y * b.shape.y * dot(b.m2.xyz, forward));
  float len = length(n);
  if (!(len > 0.0) || isinf(len)) return mat3(1.0);
  n /= len;
  vec3 t, s;
  orthonormal_basis(n, t, s);
  return mat3(t, s, n);
}

// The tile's edges in a spheroid's test space: p'' = (M (p - centre)) * Q.
TileRays stretch_rays(VplBounds b, TileRays r, mat3 q) {
  mat3 m = transpose(mat3(b.m0.xyz, b.m1.xyz, b.m2.xyz));  // rows m0, m1, m2
  TileRays o;
  o.eye = (m * (r.eye - b.sphere.xyz)) * q;
  for (int k = 0; k < 4; ++k) o.dirs[k] = (m * r.dirs[k]) * q;
  o.slopes = r.slopes;
  return o;
}

// AABB of the eight corners of stretched rays S between view depths DEPTH.
void frustum_aabb(TileRays s, vec2 depth, out vec3 lo, out vec3 hi) {
  lo = vec3(3.4e38);
  hi = vec3(-3.4e38);
  for (int k = 0; k < 4; ++k) {
    vec3 near = s.eye + depth.x * s.dirs[k], far = s.eye + depth.y * s.dirs[k];
    lo = min(lo, min(near, far));
    hi = max(hi, max(near, far));
  }
}

// Arvo's test of the unit sphere against that AABB.
bool unit_sphere_vs_frustum(TileRays s, vec2 depth) {
  vec3 lo, hi;
  frustum_aabb(s, depth, lo, hi);
  vec3 e = max(lo, 0.0) + max(-hi, 0.0);
  float r = 1.0 + TILE_MARGIN;
  return dot(e, e) <= r * r;
}

// Does volume B meet sub-frustum A (depths DEPTH_A) and, if HAS_B, B (DEPTH_B) of the tile's
// rays R. The bounding sphere goes first (cheap); a spheroid must then pass its own test.
bvec2 tile_test(VplBounds b, mat4 view, TileRays r, vec2 depth_a, vec2 depth_b, bool has_b) {
  vec3 c = (view * vec4(b.sphere.xyz, 1.0)).xyz;
  bvec2 hit = bvec2(sphere_vs_frustum(c, b.sphere.w, r.slopes, depth_a),
                    has_b && sphere_vs_frustum(c, b.sphere.w, r.slopes, depth_b));
  if (b.axis.w > 0.0 && (hit.x || hit.y)) {
    TileRays s = stretch_rays(b, r, far_plane_rotation(b, -view_axis(view, 2)));
    hit = bvec2(hit.x && unit_sphere_vs_frustum(s, depth_a), hit.y && unit_sphere_vs_frustum(s, depth_b));
  }
  return hit;
}

#endif
