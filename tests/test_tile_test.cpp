// The tile tests of tiled culling (backends/tiled/tile_cull.h) on the CPU, against sampled points:
// the paper's test is conservative (also for needles and volumes around or behind the eye), the
// far-plane rotation tightens the spheroid test, and every tighter test (the sub-frustum's planes,
// the VPL's tangent plane, depth bins, the slab) and their combinations keep every VPL that a point
// of the sub-frustum may need. No device: this binary runs in the sanitizer build too.
#include "tiles.h"
#include "volumes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace slc;
using namespace slc::test;

namespace {

enum class Place { InFrustum, AroundEye, BehindEye };

// A random VPL volume from vpl_bounds: diffuse spheres, GGX ellipsoids and spheroids down to
// needles (alpha 1e-3) and their spheres, placed at a frustum point, around the eye or behind it.
gpu::VplBounds random_bounds(Rng& r, const Tile& t, Place place, bool glossy, uint32_t bounds, double alpha) {
  VplT<float> v;
  glm::vec3 forward = -view_axis(t.view, 2);
  if (place == Place::InFrustum) v.pos = point_in_frustum(r, t, {t.depth[0].x, t.depth[1].y});
  if (place == Place::AroundEye) v.pos = t.eye + glm::vec3(r.ball()) * 0.05f;
  if (place == Place::BehindEye) v.pos = t.eye - forward * float(r.log_range(0.01, 3)) + glm::vec3(r.ball()) * 0.3f;
  v.pos += glm::vec3(r.ball()) * float(r.log_range(1e-3, 2));
  glm::dvec3 n = r.unit();
  v.normal = glm::vec3(n);
  glm::dvec3 wi = r.unit();
  if (glm::dot(wi, n) < 0) wi = -wi;
  v.wi = glm::vec3(wi);
  v.cos_i = std::max(float(glm::dot(wi, n)), 1e-6f);
  v.kind = glossy ? SLC_KIND_GLOSSY : SLC_KIND_DIFFUSE;
  v.alpha = float(alpha);
  v.flux = glm::vec3(float(r.log_range(1e-4, 10)));
  v.f0 = glm::vec3(1);
  return vpl_bounds(v, float(r.log_range(1e-3, 1)), float(r.log_range(1e-4, 1e-1)), 100.0f, bounds);
}

}  // namespace

// Whenever a point lies in both the volume and a sub-frustum (sampled from either
// side), the tile test says "intersects".
TEST(TileCull, Conservative) {
  Rng r(7);
  size_t witnessed = 0, missed = 0, trials = 0, rejected = 0;
  for (int trial = 0; trial < 30000; ++trial) {
    Tile t = random_tile(r, trial % 2 ? 20 : 1.3);
    Place place = Place(trial % 3);
    bool glossy = trial % 4 != 0;
    uint32_t bounds = trial % 7 == 0 ? SLC_BOUNDS_SPHERE : trial % 3 == 0 ? SLC_BOUNDS_SPHEROID : SLC_BOUNDS_ELLIPSOID;
    double alpha = trial % 5 == 0 ? 1e-3 : r.log_range(1e-3, 1);
    gpu::VplBounds b = random_bounds(r, t, place, glossy, bounds, alpha);
    if (!(b.sphere.w > 0)) continue;
    if (b.axis.w > 0) b = with_test_space(b, t.view, t.eye);
    glm::vec2 depth_a = tile_depth_range(t.depth[0].x, t.depth[0].y),
              depth_b = tile_depth_range(t.depth[1].x, t.depth[1].y);
    TileFrustum frustum = tile_frustum(t.slopes);
    glm::bvec2 hit = tile_test(b, t.view, frustum, depth_a, depth_b, true, SLC_TILE_TEST_AABB);
    ASSERT_EQ(tile_test(b, t.view, frustum, depth_a, depth_b, false, SLC_TILE_TEST_AABB), glm::bvec2(hit.x, false));
    for (int k = 0; k < 2; ++k) {
      ++trials;
      bool witness = false;
      for (int i = 0; i < 200 && !witness; ++i) witness = inside_volume(b, point_in_frustum(r, t, t.depth[k]));
      for (int i = 0; i < 200 && !witness; ++i) {
        glm::vec3 p = point_in_volume(r, b);
        witness = inside_volume(b, p) && in_frustum(t, t.depth[k], p);
      }
      witnessed += witness;
      rejected += !hit[k];
      if (witness && !hit[k]) {
        if (++missed < 10)
          ADD_FAILURE() << "trial " << trial << " range " << k << " place " << int(place) << " axis.w " << b.axis.w
                        << " a " << b.shape.x << " b " << b.shape.y;
      }
    }
  }
  EXPECT_EQ(missed, 0u);
  // Meaningful: many intersecting pairs, and many rejected ones.
  EXPECT_GT(witnessed, trials / 5);
  EXPECT_GT(rejected, trials / 5);
  printf("  %zu tile/volume pairs: %zu with a witness point, %zu rejected, %zu missed\n", trials, witnessed, rejected,
         missed);
}

// The far-plane rotation: the stretched far face is perpendicular to z in test space, and on
// Half-Z's thin depth slabs the rotated AABB is smaller and rejects more than the unrotated
// one, never missing a witness. Spheroids of about the tile's size, near it, down to needles.
TEST(TileCull, RotationTightens) {
  Rng r(11);
  double log_ratio = 0;
  size_t count = 0, pass_rotated = 0, pass_plain = 0, witnessed = 0, missed = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Tile t = random_tile(r, 1.3);
    glm::vec2 exact(t.depth[0].x, t.depth[1].y), depth = tile_depth_range(exact.x, exact.y);
    float width = exact.y * std::max(t.slopes.y - t.slopes.x, t.slopes.w - t.slopes.z);
    float a = width * float(r.log_range(0.1, 3)), b = a * float(r.log_range(1e-3, 1));
    glm::vec3 centre = point_in_frustum(r, t, exact) + glm::vec3(r.unit()) * a * float(r.range(0, 2));
    gpu::VplBounds v = spheroid_volume(centre, glm::vec3(r.unit()), a, b);
    TestSpace rotated = test_space(v, t.view, t.eye, far_plane_rotation(v, -view_axis(t.view, 2)));
    TestSpace plain = test_space(v, t.view, t.eye, glm::mat3(1));
    // All four edges eye + d (s x + t y - z) cross the far plane at one z: x and y have no z
    // (relative to the axes' size).
    float scale = std::max({glm::length(rotated.x), glm::length(rotated.y), glm::length(rotated.z)});
    ASSERT_NEAR(rotated.x.z, 0, 1e-4f * scale) << "trial " << trial;
    ASSERT_NEAR(rotated.y.z, 0, 1e-4f * scale) << "trial " << trial;
    EdgeBounds rotated_edges = edge_bounds(rotated, t.slopes), plain_edges = edge_bounds(plain, t.slopes);
    glm::vec3 lo, hi, plo, phi;
    frustum_aabb(rotated.eye, rotated_edges, depth, lo, hi);
    frustum_aabb(plain.eye, plain_edges, depth, plo, phi);
    auto volume = [](glm::vec3 l, glm::vec3 h) { return double(h.x - l.x) * double(h.y - l.y) * double(h.z - l.z); };
    double ratio = volume(lo, hi) / volume(plo, phi);
    if (!(ratio > 0) || !std::isfinite(ratio)) continue;  // a flat box (the range rounds to one depth)
    log_ratio += std::log(ratio);
    ++count;
    bool hit = unit_sphere_vs_frustum(rotated.eye, rotated_edges, depth);
    bool hit_plain = unit_sphere_vs_frustum(plain.eye, plain_edges, depth);
    pass_rotated += hit, pass_plain += hit_plain;
    bool witness = false;
    for (int i = 0; i < 200 && !witness; ++i) witness = inside_volume(v, point_in_frustum(r, t, exact));
    for (int i = 0; i < 200 && !witness; ++i) {
      glm::vec3 p = point_in_volume(r, v);
      witness = inside_volume(v, p) && in_frustum(t, exact, p);
    }
    witnessed += witness;
    missed += witness && !hit;
  }
  ASSERT_GT(count, 15000u);
  double mean_ratio = std::exp(log_ratio / double(count));
  printf(
      "  %zu spheroid/tile pairs: AABB volume rotated / unrotated (geometric mean) %.3f; pass rotated %zu, "
      "unrotated %zu, witnessed %zu\n",
      count, mean_ratio, pass_rotated, pass_plain, witnessed);
  EXPECT_LT(mean_ratio, 0.5);
  EXPECT_LT(pass_rotated, pass_plain);
  EXPECT_EQ(missed, 0u);
  EXPECT_GT(witnessed, count / 10);
}

namespace {

// A random VPL near the tile (diffuse spheres, GGX spheroids down to needles, their spheres)
// and its volume with every per-frame record.
struct Volume {
  VplT<float> vpl;
  gpu::VplBounds bounds;
};

Volume random_volume(Rng& r, const Tile& t, int trial) {
  Volume o;
  VplT<float>& v = o.vpl;
  v.pos = point_in_frustum(r, t, {t.depth[0].x, t.depth[1].y}) + glm::vec3(r.ball()) * float(r.log_range(1e-3, 2));
  if (trial % 5 == 0) v.pos = t.eye + glm::vec3(r.ball()) * 0.05f;  // around the eye
  v.normal = glm::vec3(r.unit());
  glm::dvec3 wi = r.unit();
  if (glm::dot(wi, glm::dvec3(v.normal)) < 0) wi = -wi;
  v.wi = glm::vec3(wi);
  v.cos_i = std::max(glm::dot(v.wi, v.normal), 1e-6f);
  v.kind = trial % 4 ? SLC_KIND_GLOSSY : SLC_KIND_DIFFUSE;
  v.alpha = float(trial % 3 == 0 ? 1e-3 : r.log_range(1e-3, 1));
  v.flux = glm::vec3(float(r.log_range(1e-4, 10)));
  v.f0 = glm::vec3(1);
  gpu::VplBounds b = vpl_bounds(v, float(r.log_range(1e-3, 1)), float(r.log_range(1e-4, 1e-1)), 100.0f,
                                trial % 7 == 0   ? SLC_BOUNDS_SPHERE
                                : trial % 3 == 0 ? SLC_BOUNDS_SPHEROID
                                                 : SLC_BOUNDS_ELLIPSOID);
  if (b.axis.w > 0) b = with_test_space(b, t.view, t.eye);
  o.bounds = with_view_planes(b, t.view, v.pos, v.normal);
  return o;
}

// A point the exact test may accept: inside the volume and in front of the VPL's surface.
bool may_accept(const Volume& v, glm::vec3 p) {
  return inside_volume(v.bounds, p) && glm::dot(glm::dvec3(v.vpl.normal), glm::dvec3(p) - glm::dvec3(v.vpl.pos)) > 0;
}

}  // namespace

// Whenever a point the exact test may accept lies in a sub-frustum (sampled from the frustum and
// from the volume), every combination of tests keeps the VPL there; with depth bins and a slab
// even when the range's bin mask and slab (along a random normal) hold only that point. Planes and
// AABB each reject pairs the other keeps; the tangent plane, the slab and the bins reject pairs.
TEST(TileCulling, TestsConservative) {
  Rng r(29);
  const uint32_t bins = 32;
  size_t trials = 0, witnessed = 0, missed = 0;
  size_t kept[16] = {}, only_planes = 0, only_aabb = 0, by_tangent = 0, by_slab = 0, by_bins = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Tile t = random_tile(r, r.u() < 0.5 ? 1.3 : 20);
    Volume v = random_volume(r, t, trial);
    if (!(v.bounds.sphere.w > 0)) continue;
    glm::vec4 sphere = view_sphere(v.bounds, t.view);
    for (int k = 0; k < 2; ++k) {
      glm::vec3 witness(NAN);
      for (int i = 0; i < 200 && std::isnan(witness.x); ++i) {
        glm::vec3 p = point_in_frustum(r, t, t.depth[k]);
        if (may_accept(v, p)) witness = p;
      }
      for (int i = 0; i < 200 && std::isnan(witness.x); ++i) {
        glm::vec3 p = point_in_volume(r, v.bounds);
        if (may_accept(v, p) && in_frustum(t, t.depth[k], p)) witness = p;
      }
      ++trials;
      TileCulling c{tile_frustum(t.slopes),
                    tile_depth_range(t.depth[0].x, t.depth[0].y),
                    tile_depth_range(t.depth[1].x, t.depth[1].y),
                    true,
                    0,
                    0,
                    t.depth[0].x,
                    0};
      c.bin_scale = depth_bin_scale(t.depth[0].x, t.depth[1].y, bins);
      // The range's bins: the witness's only, or (no witness) a random bin of the range.
      float d = std::isnan(witness.x) ? float(r.range(t.depth[k].x, t.depth[k].y)) : float(-to_view(t, witness).z);
      (k ? c.bins_b : c.bins_a) = 1u << depth_bin(d, c.z_min, c.bin_scale, bins);
      // The range's slab: the witness's n.p only, or (no witness) that of a random frustum point.
      c.slab_n = glm::vec3(r.unit());
      glm::vec3 p = std::isnan(witness.x) ? point_in_frustum(r, t, t.depth[k]) : witness;
      (k ? c.slab_b : c.slab_a) = glm::vec2(glm::dot(c.slab_n, p));
      bool hit[16];
      for (uint32_t tests = 0; tests < 16; ++tests) hit[tests] = candidate_test(sphere, v.bounds, c, tests, 0)[k];
      bool binned = candidate_test(sphere, v.bounds, c, kAllTileTests, bins)[k];
      for (uint32_t tests = 0; tests < 16; ++tests) kept[tests] += hit[tests];
      only_planes += hit[SLC_TILE_TEST_AABB] && !hit[SLC_TILE_TEST_PLANES];
      only_aabb += hit[SLC_TILE_TEST_PLANES] && !hit[SLC_TILE_TEST_AABB];
      by_tangent += hit[0] && !hit[SLC_TILE_TEST_TANGENT];
      by_slab += hit[0] && !hit[SLC_TILE_TEST_SLAB];
      by_bins += hit[kAllTileTests] && !binned;
      if (std::isnan(witness.x)) continue;
      ++witnessed;
      bool lost = !binned;
      for (bool h : hit) lost |= !h;
      if (lost && ++missed < 10) ADD_FAILURE() << "trial " << trial << " range " << k << " kind " << v.vpl.kind;
    }
  }
  printf(
      "  %zu pairs, %zu witnessed: kept by sphere %zu, +aabb %zu, +planes %zu, +both %zu, +all %zu; planes alone "
      "reject %zu the AABB keeps, the AABB %zu; tangent plane rejects %zu, slab %zu, bins %zu\n",
      trials, witnessed, kept[0], kept[1], kept[2], kept[3], kept[kAllTileTests], only_planes, only_aabb, by_tangent,
      by_slab, by_bins);
  EXPECT_EQ(missed, 0u);
  EXPECT_GT(witnessed, trials / 5);
  EXPECT_GT(only_planes, 0u);
  EXPECT_GT(only_aabb, 0u);
  EXPECT_GT(by_tangent, trials / 100);
  EXPECT_GT(by_slab, trials / 100);
  EXPECT_GT(by_bins, 0u);  // only where the one bin misses the volume: no witness there
}
