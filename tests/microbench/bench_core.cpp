// CPU microbenchmarks of the shared core (google/benchmark): culling-volume construction
// (harness/core/slc_math.h) and the tile-vs-volume tests of the tiled backend (backends/tiled/tile_cull.h).
// Every benchmark runs a fixed batch of kBatch items per iteration; items_per_second
// (SetItemsProcessed, a kIsRate counter) is VPLs bounded, or volume-tile tests, or points tested.
#include "slc_math.h"
#include "tiled/tile_cull.h"

#include <benchmark/benchmark.h>
#include <glm/gtc/matrix_transform.hpp>
#include <random>
#include <vector>

namespace {

using namespace slc;

constexpr size_t kBatch = 4096;  // items per iteration; a power of two (index masks)
constexpr float kDelta = 5e-4f, kExtent = 4.0f;

glm::vec3 random_unit(std::mt19937& rng) {
  std::normal_distribution<float> g;
  glm::vec3 v;
  do v = glm::vec3(g(rng), g(rng), g(rng));
  while (glm::dot(v, v) < 1e-8f);
  return glm::normalize(v);
}

// KBATCH VPLs in [-1, 1]^3 (in front of the camera below), fixed seed: every run sees the same data.
std::vector<VplT<float>> make_vpls(int kind, float alpha) {
  std::mt19937 rng(1234u + uint32_t(kind));
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<VplT<float>> vpls(kBatch);
  for (VplT<float>& v : vpls) {
    v.pos = glm::vec3(u(rng), u(rng), u(rng)) * 2.0f - 1.0f;
    v.normal = random_unit(rng);
    glm::vec3 wi = random_unit(rng);
    if (glm::dot(wi, v.normal) < 0) wi = -wi;
    v.wi = wi;
    v.cos_i = std::max(glm::dot(wi, v.normal), 1e-3f);
    v.flux = glm::vec3(u(rng), u(rng), u(rng)) * 1e-2f + 1e-4f;
    v.f0 = glm::vec3(0.04f);
    v.alpha = alpha;
    v.kind = kind;
  }
  return vpls;
}

std::vector<float> make_xi() {
  std::vector<float> xi(kBatch);
  for (size_t i = 0; i < kBatch; ++i) xi[i] = vpl_xi(1u, uint32_t(i));
  return xi;
}

std::vector<gpu::VplBounds> make_bounds(int kind, float alpha, uint32_t bounds) {
  std::vector<VplT<float>> vpls = make_vpls(kind, alpha);
  std::vector<float> xi = make_xi();
  std::vector<gpu::VplBounds> b(kBatch);
  for (size_t i = 0; i < kBatch; ++i) b[i] = vpl_bounds(vpls[i], xi[i], kDelta, kExtent, bounds);
  return b;
}

// ---- bounding volume construction --------------------------------------------------------

void BM_vpl_bounds_diffuse(benchmark::State& state) {
  std::vector<VplT<float>> vpls = make_vpls(SLC_KIND_DIFFUSE, 1.0f);
  std::vector<float> xi = make_xi();
  for (auto _ : state)
    for (size_t i = 0; i < kBatch; ++i) {
      gpu::VplBounds b = vpl_bounds(vpls[i], xi[i], kDelta, kExtent, SLC_BOUNDS_ELLIPSOID);
      benchmark::DoNotOptimize(b);
    }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kBatch));
}
BENCHMARK(BM_vpl_bounds_diffuse);

// Args: alpha in thousandths, SLC_BOUNDS_* (0: ellipsoids where smaller than the scene ball).
void BM_vpl_bounds_glossy(benchmark::State& state) {
  float alpha = float(state.range(0)) * 1e-3f;
  uint32_t bounds = uint32_t(state.range(1));
  std::vector<VplT<float>> vpls = make_vpls(SLC_KIND_GLOSSY, alpha);
  std::vector<float> xi = make_xi();
  size_t spheroids = 0;
  for (auto _ : state)
    for (size_t i = 0; i < kBatch; ++i) {
      gpu::VplBounds b = vpl_bounds(vpls[i], xi[i], kDelta, kExtent, bounds);
      benchmark::DoNotOptimize(b);
    }
  for (size_t i = 0; i < kBatch; ++i) spheroids += vpl_bounds(vpls[i], xi[i], kDelta, kExtent, bounds).axis.w > 0;
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kBatch));
  state.counters["spheroid_fraction"] = double(spheroids) / double(kBatch);
}
BENCHMARK(BM_vpl_bounds_glossy)->ArgNames({"alpha_milli", "bounds"})->ArgsProduct({{1, 10, 100, 300, 1000}, {0, 2}});

// ---- tile-vs-volume tests ----------------------------------------------------------------

// A fixed camera looking at [-1, 1]^3 from +z, a 640x360 screen cut into 16x16 tiles, each with
// a depth range that spans the cube.
struct Tiles {
  glm::mat4 view;
  glm::vec3 eye, forward;
  std::vector<TileFrustum> frustums;
  std::vector<glm::vec2> depth;
};

const Tiles& tiles() {
  static Tiles t = [] {
    Tiles t;
    t.eye = glm::vec3(0.3f, 0.4f, 3.5f);
    t.view = glm::lookAt(t.eye, glm::vec3(0), glm::vec3(0, 1, 0));
    t.forward = -view_axis(t.view, 2);
    glm::uvec2 screen(640, 360);
    glm::vec2 tan(0.6f * 640.0f / 360.0f, 0.6f);
    std::mt19937 rng(99u);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (uint32_t y = 0; y < screen.y; y += 16)
      for (uint32_t x = 0; x < screen.x; x += 16) {
        glm::uvec2 lo(x, y), hi = glm::min(lo + 16u, screen);
        t.frustums.push_back(tile_frustum(tile_slopes(lo, hi, screen, tan)));
        float d0 = 2.0f + 2.0f * u(rng), d1 = d0 + 0.05f + 0.5f * u(rng);
        t.depth.push_back(tile_depth_range(d0, d1));
      }
    return t;
  }();
  return t;
}

// The (volume, tile) pair of item I: volumes cycle fast, tiles slowly, so every pair is distinct
// within a batch and the branch pattern is not periodic in the batch.
inline size_t tile_of(size_t i, size_t iteration, size_t tile_count) { return (i / 7 + iteration * 13) % tile_count; }

// Sphere vs sub-frustum (the first test every volume takes), on the bounding spheres of VPLs of
// Arg(0) kind (0 diffuse, 1 glossy with alpha 0.1 in sphere mode).
void BM_sphere_vs_frustum(benchmark::State& state) {
  int kind = int(state.range(0));
  std::vector<gpu::VplBounds> b = make_bounds(kind, 0.1f, SLC_BOUNDS_SPHERE);
  const Tiles& t = tiles();
  std::vector<glm::vec3> centres(kBatch);
  for (size_t i = 0; i < kBatch; ++i) centres[i] = glm::vec3(t.view * glm::vec4(glm::vec3(b[i].sphere), 1.0f));
  size_t hits = 0, iteration = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < kBatch; ++i) {
      size_t k = tile_of(i, iteration, t.frustums.size());
      bool hit = sphere_vs_frustum(centres[i], b[i].sphere.w, t.frustums[k], t.depth[k]);
      hits += hit;
    }
    ++iteration;
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kBatch));
  state.counters["hit_fraction"] = double(hits) / double(std::max<size_t>(iteration * kBatch, 1));
}
BENCHMARK(BM_sphere_vs_frustum)->ArgName("glossy")->Arg(0)->Arg(1);

// Spheroid vs sub-frustum: the tile's AABB in the unit sphere's test space and Arvo's sphere-AABB
// test, with the far-plane rotation Q (rotate:1) or Q = I (rotate:0) in the test space, which is
// computed once per volume (as vpl_bounds.comp does per frame). alpha_milli: GGX alpha in thousandths. Only the
// volumes that are spheroids take part (spheroid_fraction of the VPLs). hit_fraction compares
// the tightness of the two AABBs (both are conservative; the lower, the fewer false hits).
void BM_spheroid_vs_frustum(benchmark::State& state) {
  float alpha = float(state.range(0)) * 1e-3f;
  bool rotate = state.range(1) != 0;
  std::vector<gpu::VplBounds> all = make_bounds(SLC_KIND_GLOSSY, alpha, SLC_BOUNDS_ELLIPSOID), b;
  for (const gpu::VplBounds& v : all)
    if (v.axis.w > 0) b.push_back(v);
  if (b.empty()) {
    state.SkipWithError("no spheroids at this alpha");
    return;
  }
  while (b.size() < kBatch) b.insert(b.end(), b.begin(), b.begin() + std::min(b.size(), kBatch - b.size()));
  const Tiles& t = tiles();
  std::vector<TestSpace> spaces;
  for (const gpu::VplBounds& v : b)
    spaces.push_back(test_space(v, t.view, t.eye, rotate ? far_plane_rotation(v, t.forward) : glm::mat3(1.0f)));
  auto pair_hit = [&](size_t i, size_t k) {
    return unit_sphere_vs_frustum(spaces[i].eye, edge_bounds(spaces[i], t.frustums[k].slopes), t.depth[k]);
  };
  size_t hits = 0, iteration = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < kBatch; ++i) hits += pair_hit(i, tile_of(i, iteration, t.frustums.size()));
    ++iteration;
  }
  benchmark::DoNotOptimize(hits);
  // Tightness on the same fixed (volume, tile) pairs for both variants, whatever the number of
  // timed iterations: the fraction of pairs the test lets through.
  size_t fixed_hits = 0;
  const size_t kFixedIterations = 64;
  for (size_t it = 0; it < kFixedIterations; ++it)
    for (size_t i = 0; i < kBatch; ++i) fixed_hits += pair_hit(i, tile_of(i, it, t.frustums.size()));
  size_t spheroids = 0;
  for (const gpu::VplBounds& v : all) spheroids += v.axis.w > 0;
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kBatch));
  state.counters["hit_fraction"] = double(fixed_hits) / double(kFixedIterations * kBatch);
  state.counters["spheroid_fraction"] = double(spheroids) / double(all.size());
}
BENCHMARK(BM_spheroid_vs_frustum)->ArgNames({"alpha_milli", "rotate"})->ArgsProduct({{100, 300, 1000}, {0, 1}});

// The whole per-pair test of the tiled backend against both Half-Z ranges of a tile, as
// tile_cull.comp runs it: the VPL's view-space sphere (its per-frame record), then the spheroid
// test with the stored test space where the volume is one. Per pair only: the per-VPL records
// are made once, outside the timed loop. Args: kind (0 diffuse, 1 glossy), alpha in thousandths.
void BM_tile_test(benchmark::State& state) {
  int kind = int(state.range(0));
  float alpha = float(state.range(1)) * 1e-3f;
  std::vector<gpu::VplBounds> b = make_bounds(kind, alpha, SLC_BOUNDS_ELLIPSOID);
  const Tiles& t = tiles();
  std::vector<glm::vec4> spheres;
  for (gpu::VplBounds& v : b) {
    if (v.axis.w > 0) v = with_test_space(v, t.view, t.eye);
    spheres.push_back(view_sphere(v, t.view));
  }
  size_t hits = 0, iteration = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < kBatch; ++i) {
      size_t k = tile_of(i, iteration, t.frustums.size());
      glm::vec2 d = t.depth[k], mid = glm::vec2(0.5f * (d.x + d.y)), depth_a(d.x, mid.x), depth_b(mid.y, d.y);
      glm::bvec2 hit = sphere_test(spheres[i], t.frustums[k], depth_a, depth_b, true);
      if (spheres[i].w < 0 && (hit.x || hit.y)) hit = ellipsoid_test(b[i], hit, t.frustums[k].slopes, depth_a, depth_b);
      hits += hit.x + hit.y;
    }
    ++iteration;
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kBatch));
  state.counters["hits_per_test"] = double(hits) / double(std::max<size_t>(iteration * kBatch, 1));
}
BENCHMARK(BM_tile_test)
    ->ArgNames({"glossy", "alpha_milli"})
    ->Args({0, 1000})
    ->Args({1, 10})
    ->Args({1, 100})
    ->Args({1, 300});

// ---- point test --------------------------------------------------------------------------

// inside_bounds on a mix of volumes: Arg(0) = 0 spheres (diffuse VPLs), 1 spheroids (glossy,
// alpha 0.1); points near each volume so that both outcomes occur.
void BM_inside_bounds(benchmark::State& state) {
  int kind = int(state.range(0));
  std::vector<gpu::VplBounds> b = make_bounds(kind, 0.1f, SLC_BOUNDS_ELLIPSOID);
  std::mt19937 rng(7u);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<glm::vec3> points(kBatch);
  for (size_t i = 0; i < kBatch; ++i)
    points[i] = glm::vec3(b[i].sphere) + glm::vec3(u(rng), u(rng), u(rng)) * std::min(b[i].sphere.w, 8.0f);
  size_t inside = 0;
  for (auto _ : state)
    for (size_t i = 0; i < kBatch; ++i) inside += inside_bounds(b[i], points[i]);
  benchmark::DoNotOptimize(inside);
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(kBatch));
  state.counters["inside_fraction"] =
      double(inside) / double(std::max<int64_t>(int64_t(state.iterations()) * int64_t(kBatch), 1));
}
BENCHMARK(BM_inside_bounds)->ArgName("glossy")->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
