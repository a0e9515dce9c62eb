// Tile-vs-volume tests of the tiled backend: a VPL's volume against a tile's sub-frustum.
// Mirrors backends/tiled/tile_cull.h formula for formula (same names, same guards);
// tests/test_tile_test.cpp holds the C++ version conservative on sampled points, test_tiled.cpp and
// test_tile_culling.cpp the two in agreement.
//
// A tile's sub-frustum: the screen rectangle of its pixels, as view-space slopes x/depth and
// y/depth (view space looks down -z, depth = -z), between two view depths. What depends on the
// VPL and the camera only is computed once per VPL and frame (vpl_records.glsl, stored by the
// front end's vpl_bounds.comp), so a tile's corner there costs one multiply-add per axis and term.
#ifndef SLC_TILE_CULL_GLSL
#define SLC_TILE_CULL_GLSL
#include "vpl_records.glsl"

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

// A tile's sub-frustum sides: the slopes and the lengths sqrt(1 + s^2) of the side planes'
// normals (1, 0, s), once per tile.
struct TileFrustum {
  vec4 slopes;
  vec4 norms;
};

TileFrustum tile_frustum(vec4 slopes) {
  TileFrustum t;
  t.slopes = slopes;
  t.norms = sqrt(1.0 + slopes * slopes);
  return t;
}

// Sphere (view-space centre C, radius R) vs sub-frustum: the four side planes through the eye,
// near and far, and Arvo's sphere-box test against the sub-frustum's view-space AABB. Each test
// alone is conservative; together they reject both the box's corners and the planes' wedges.
bool sphere_vs_frustum(vec3 c, float radius, TileFrustum t, vec2 depth) {
  float r = radius * (1.0 + TILE_MARGIN);
  float d = -c.z;
  vec4 s = t.slopes;
  if (d + r < depth.x || d - r > depth.y) return false;
  if (c.x - s.x * d < -r * t.norms.x) return false;
  if (s.y * d - c.x < -r * t.norms.y) return false;
  if (c.y - s.z * d < -r * t.norms.z) return false;
  if (s.w * d - c.y < -r * t.norms.w) return false;
  vec3 lo = vec3(min(s.x * depth.x, s.x * depth.y), min(s.z * depth.x, s.z * depth.y), -depth.y);
  vec3 hi = vec3(max(s.y * depth.x, s.y * depth.y), max(s.w * depth.x, s.w * depth.y), -depth.x);
  vec3 e = max(lo - c, 0.0) + max(c - hi, 0.0);
  return dot(e, e) <= r * r;
}

// An ellipsoid's reach along the view depth from its centre: its support along z (see below).
float ellipsoid_depth_reach(vec4 view_axis, vec4 view_minor) {
  return sqrt(view_axis.w + view_axis.z * view_axis.z + view_minor.z * view_minor.z);
}

// The ellipsoid (view-space centre C, VIEW_AXIS and VIEW_MINOR as stored) against the sub-frustum's
// six planes. Its support along a plane's normal n, how far it reaches past the plane through its
// centre, is sqrt(c^2 |n|^2 + (n.u)^2 + (n.v)^2) (u, v the two axes): in unit-sphere space the plane
// is a plane at distance (n.c + offset) / support from the origin, so each plane's test is exact
// (planes stay planes under the stretch). The side normals (1, 0, s) have |n| = norms, near and far
// (0, 0, 1).
bool ellipsoid_vs_planes(vec3 c, vec4 view_axis, vec4 view_minor, TileFrustum t, vec2 depth) {
  float m = 1.0 + TILE_MARGIN, d = -c.z;
  vec3 u = view_axis.xyz, v = view_minor.xyz;
  vec4 s = t.slopes;
  float hz = m * ellipsoid_depth_reach(view_axis, view_minor);
  if (d + hz < depth.x || d - hz > depth.y) return false;
  vec4 nu = vec4(u.x, u.x, u.y, u.y) + s * u.z, nv = vec4(v.x, v.x, v.y, v.y) + s * v.z;  // of each side, up to sign
  vec4 h = m * sqrt(view_axis.w * t.norms * t.norms + nu * nu + nv * nv);
  if (c.x - s.x * d < -h.x) return false;
  if (s.y * d - c.x < -h.y) return false;
  if (c.y - s.z * d < -h.z) return false;
  if (s.w * d - c.y < -h.w) return false;
  return true;
}

// Is part of the sub-frustum in front of the VPL's tangent plane PLANE? n.p is linear, so its
// largest value over the sub-frustum is at a corner depth (x, y, -1): per term the larger slope,
// then the larger depth. A NaN plane (degenerate normal) keeps the VPL.
bool tangent_plane_vs_frustum(vec4 plane, vec4 s, vec2 depth) {
  float e = max(plane.x * s.x, plane.x * s.y) + max(plane.y * s.z, plane.y * s.w) - plane.z;
  float reach = max(depth.x * e, depth.y * e);
  return !(reach + plane.w < -TILE_MARGIN * (abs(reach) + abs(plane.w)));
}

// The slab of a tile's surface: the range of n.p over the (world-space) pixels of a Half-Z
// range, for one normal n of the tile's (its first pixel's). Every pixel lies in it whatever n
// is, and where the frustum is a thick wedge over a slanted surface a plane makes it thin. A
// volume meets the slab only if its support along n (an ellipsoid's: sqrt(c^2 |n|^2 + (a^2 - c^2)
// (n.e0)^2 + (b^2 - c^2) (n.e1)^2)) reaches the range from its centre. The slack covers the float
// error of n.p and n.c, relative to |n|.|c| and the volume's reach (a pixel in the volume is
// within its radius of the centre).
bool volume_vs_slab(VplBounds b, vec3 n, vec2 slab) {
  vec3 c = b.sphere.xyz;
  float a2 = b.shape.x * b.shape.x, b2 = b.shape.y * b.shape.y, c2 = b.shape.z * b.shape.z;
  float na = dot(n, b.axis.xyz), nb = b.axis.w > 0.0 ? dot(n, normalize(b.m1.xyz)) : 0.0;
  float h = b.axis.w > 0.0 ? sqrt(c2 * dot(n, n) + (a2 - c2) * na * na + (b2 - c2) * nb * nb) : b.sphere.w * length(n);
  float s = dot(n, c), slack = TILE_MARGIN * (h + 2.0 * (dot(abs(n), abs(c)) + b.sphere.w));
  return !(s + h + slack < slab.x || s - h - slack > slab.y);
}

// 2.5D culling [Harada12]: a tile's depth range [z_min, z_max] in BINS equal bins, a bit mask of
// the bins holding pixels per sub-frustum; a volume reaches the bins its view-depth extent
// overlaps. Rounding is monotone, so a depth between two others falls in a bin between theirs.
float depth_bin_scale(float z_min, float z_max, uint bins) { return z_max > z_min ? float(bins) / (z_max - z_min) : 0.0; }

uint depth_bin(float depth, float z_min, float scale, uint bins) {
  return uint(clamp((depth - z_min) * scale, 0.0, float(bins - 1)));
}

// The bins a volume of view-space centre C and depth support HZ (its reach along view z) overlaps.
uint volume_bins(vec3 c, float hz, float z_min, float scale, uint bins) {
  float d = -c.z, slack = TILE_MARGIN * (abs(d) + hz);
  uint lo = depth_bin(d - hz - slack, z_min, scale, bins), hi = depth_bin(d + hz + slack, z_min, scale, bins);
  return (2u << hi) - (1u << lo);  // bits lo .. hi; 2u << 31 wraps to 0, as it should
}

// A tile's culling state: its sides, Half-Z's two depth ranges and, with depth bins, each
// range's mask (bins_a, bins_b) over [z_min, z_min + bins / bin_scale], and each range's slab.
struct TileCulling {
  TileFrustum frustum;
  vec2 depth_a, depth_b;
  bool has_b;
  uint bins_a, bins_b;
  float z_min, bin_scale;
  vec3 slab_n;  // the slab's normal, (0, 0, 0): no slab
  vec2 slab_a, slab_b;
};

// The extreme edge directions of the sub-frustum in test space, per axis: a corner is
// eye'' + d (s x'' + t y'' - z'') with s in {x0, x1}, t in {y0, y1} and d > 0, so over the four
// edges the smallest and largest terms separate. Shared by both Half-Z ranges.
struct EdgeBounds {
  vec3 lo, hi;
};

EdgeBounds edge_bounds(TestSpace s, vec4 slopes) {
  vec3 x0 = slopes.x * s.x, x1 = slopes.y * s.x, y0 = slopes.z * s.y, y1 = slopes.w * s.y;
  EdgeBounds e;
  e.lo = min(x0, x1) + min(y0, y1) - s.z;
  e.hi = max(x0, x1) + max(y0, y1) - s.z;
  return e;
}

// AABB of the eight corners between view depths DEPTH: per axis the extremes over d of d lo and d hi.
void frustum_aabb(vec3 eye, EdgeBounds e, vec2 depth, out vec3 lo, out vec3 hi) {
  lo = eye + min(depth.x * e.lo, depth.y * e.lo);
  hi = eye + max(depth.x * e.hi, depth.y * e.hi);
}

// Arvo's test of the unit sphere against that AABB.
bool unit_sphere_vs_frustum(vec3 eye, EdgeBounds e, vec2 depth) {
  vec3 lo, hi;
  frustum_aabb(eye, e, depth, lo, hi);
  vec3 d = max(lo, 0.0) + max(-hi, 0.0);
  float r = 1.0 + TILE_MARGIN;
  return dot(d, d) <= r * r;
}

// Does the bounding sphere S (view_sphere) meet sub-frustum A (depths DEPTH_A) and, if HAS_B,
// B (DEPTH_B) of tile T. An ellipsoid's hits must then pass its own test (ellipsoid_test).
bvec2 sphere_test(vec4 s, TileFrustum t, vec2 depth_a, vec2 depth_b, bool has_b) {
  float r = abs(s.w);
  return bvec2(sphere_vs_frustum(s.xyz, r, t, depth_a), has_b && sphere_vs_frustum(s.xyz, r, t, depth_b));
}

bvec2 ellipsoid_test(VplBounds b, bvec2 hit, vec4 slopes, vec2 depth_a, vec2 depth_b) {
  TestSpace s = stored_test_space(b);
  EdgeBounds e = edge_bounds(s, slopes);
  return bvec2(hit.x && unit_sphere_vs_frustum(s.eye, e, depth_a), hit.y && unit_sphere_vs_frustum(s.eye, e, depth_b));
}

// Candidate SPHERE (view_sphere) with record B against tile T, as tile_cull.comp runs it: the
// sphere, then the TESTS (SLC_TILE_TEST_*) where it hit, the depth bins last if BINS > 0.
bvec2 candidate_test(vec4 sphere, VplBounds b, TileCulling t, uint tests, uint bins) {
  if (sphere.w == 0.0) return bvec2(false);  // radius 0: the VPL reaches nothing
  bvec2 hit = sphere_test(sphere, t.frustum, t.depth_a, t.depth_b, t.has_b);
  if (!(hit.x || hit.y)) return hit;
  vec3 c = sphere.xyz;
  bool ellipsoid = sphere.w < 0.0;
  if (ellipsoid && (tests & SLC_TILE_TEST_PLANES) != 0u)
    hit = bvec2(hit.x && ellipsoid_vs_planes(c, b.view_axis, b.view_minor, t.frustum, t.depth_a),
                hit.y && ellipsoid_vs_planes(c, b.view_axis, b.view_minor, t.frustum, t.depth_b));
  if (ellipsoid && (tests & SLC_TILE_TEST_AABB) != 0u && (hit.x || hit.y))
    hit = ellipsoid_test(b, hit, t.frustum.slopes, t.depth_a, t.depth_b);
  if ((tests & SLC_TILE_TEST_TANGENT) != 0u && (hit.x || hit.y))
    hit = bvec2(hit.x && tangent_plane_vs_frustum(b.view_plane, t.frustum.slopes, t.depth_a),
                hit.y && tangent_plane_vs_frustum(b.view_plane, t.frustum.slopes, t.depth_b));
  if ((tests & SLC_TILE_TEST_SLAB) != 0u && (hit.x || hit.y))
    hit = bvec2(hit.x && volume_vs_slab(b, t.slab_n, t.slab_a), hit.y && volume_vs_slab(b, t.slab_n, t.slab_b));
  if (bins > 0u && (hit.x || hit.y)) {
    float hz = ellipsoid ? (1.0 + TILE_MARGIN) * ellipsoid_depth_reach(b.view_axis, b.view_minor)
                        : abs(sphere.w) * (1.0 + TILE_MARGIN);
    uint reach = volume_bins(c, hz, t.z_min, t.bin_scale, bins);
    hit = bvec2(hit.x && (reach & t.bins_a) != 0u, hit.y && (reach & t.bins_b) != 0u);
  }
  return hit;
}

#endif
