// The tiled backend: its image and accepted counts equal the unculled estimate's, the GLSL
// agrees with tile_cull.h (whose tests are conservative: test_tile_test.cpp), and empty tiles
// cost nothing and produce zero.
#include "error.h"
#include "frame_tiles.h"
#include "gpu.h"
#include "tiled/tiled.h"

#include <algorithm>
#include <cstdio>
#include <fmt/core.h>

using namespace slc;
using namespace slc::test;

namespace {

// One stats frame of a backend, in shading layout, with what a CPU recount needs.
struct Frame {
  FrameLayout layout;
  gpu::FrameData data;
  std::vector<glm::vec4> shading;
  std::vector<glm::uvec2> stats;  // (tested, accepted), both lobes together
  std::vector<uint32_t> firsts;   // subset s: VPLs [firsts[s], firsts[s + 1])
  std::vector<float> indirect;
  std::vector<gpu::GSample> samples;
  std::vector<gpu::VplBounds> bounds;
  std::vector<glm::vec4> spheres;
  std::vector<gpu::Vpl> vpls;
  nlohmann::json report;
};

// BATCH > 0: the tiled backend with that batch size, whatever BACKEND says.
Frame render_stats(const Scene& scene, const FrameSettings& s, const std::string& backend,
                   const BackendOptions& options = {}, uint32_t batch = 0) {
  Device& d = device();
  uint32_t before = *d.validation_messages;
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  Frame out;
  {
    BackendOptions resolved = backend_options(options, f.layout);
    auto b = batch ? create_tiled(d, f.layout, resolved, batch) : create_backend(d, backend, f.layout, resolved);
    GpuTimer timer = create_timer(d, 64);
    render_frame(d, f, *b, timer, true);
    out.report = b->report();
  }
  out.layout = f.layout;
  out.data = f.data;
  out.shading = read_shading(f);
  const glm::uvec4* stats = static_cast<const glm::uvec4*>(f.stats.data);
  for (size_t i = 0; i < out.shading.size(); ++i)
    out.stats.push_back(glm::uvec2(stats[i].x + stats[i].z, stats[i].y + stats[i].w));
  out.firsts = read_subset_firsts(f);
  const float* indirect = static_cast<const float*>(f.indirect.data);
  out.indirect.assign(indirect, indirect + size_t(s.width) * s.height * 4);
  out.samples = read_samples(f);
  out.bounds = read_bounds(f);
  out.spheres = read_spheres(f);
  out.vpls = read_vpls(f);
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages while rendering with " << backend;
  return out;
}

std::vector<float> rgba(const std::vector<glm::vec4>& v) {
  std::vector<float> o;
  for (auto& x : v) o.insert(o.end(), {x.r, x.g, x.b, x.a});
  return o;
}

struct Comparison {
  double rmse = 0;
  uint64_t tested_tiled = 0, tested_unculled = 0, accepted = 0;
};

// The tiled frame reproduces the unculled one: image, and no VPL lost or gained per pixel.
Comparison expect_same(const Frame& tiled, const Frame& unculled, const std::string& what) {
  Comparison c;
  c.rmse = relative_rmse(rgba(tiled.shading), rgba(unculled.shading));
  EXPECT_LT(c.rmse, 1e-5) << what << ": shading";
  EXPECT_LT(relative_rmse(tiled.indirect, unculled.indirect), 1e-5) << what << ": indirect";
  size_t lost = 0, more_tested = 0;
  for (size_t i = 0; i < tiled.stats.size(); ++i) {
    lost += tiled.stats[i].y != unculled.stats[i].y;
    more_tested += tiled.stats[i].x > unculled.stats[i].x;
    c.tested_tiled += tiled.stats[i].x, c.tested_unculled += unculled.stats[i].x, c.accepted += tiled.stats[i].y;
  }
  EXPECT_EQ(lost, 0u) << what << ": pixels whose accepted count differs from the unculled one";
  EXPECT_EQ(more_tested, 0u) << what << ": pixels testing more VPLs than the unculled loop";
  return c;
}

}  // namespace

// Equal images and accepted counts, both scenes, both bounds, N = 1 and 8, both ranges.
TEST(TiledGpu, MatchesUnculled) {
  for (std::string name : {"cornell-box", "glossy-ring"}) {
    Scene scene = load_scene(name);
    for (bool sphere : {false, true})
      for (int n : {1, 8})
        for (bool fixed : {false, true}) {
          FrameSettings s = small_frame(scene, 96, 64, 32, n);
          s.bounds = sphere ? SLC_BOUNDS_SPHERE : SLC_BOUNDS_ELLIPSOID, s.fixed_range = fixed;
          std::string what = fmt::format("{} bounds {} N {} range {}", name, sphere ? "sphere" : "ellipsoid", n,
                                         fixed ? "fixed" : "stochastic");
          Frame t = render_stats(scene, s, "tiled"), u = render_stats(scene, s, "unculled");
          Comparison c = expect_same(t, u, what);
          // The delta culls: lists are shorter than the subset, yet VPLs are accepted.
          EXPECT_LT(c.tested_tiled, c.tested_unculled) << what;
          EXPECT_GT(c.accepted, 0u) << what;
          printf("  %-45s tested/pixel tiled %7.2f unculled %7.2f, accepted %6.2f, rel. RMSE %.1e\n", what.c_str(),
                 double(c.tested_tiled) / t.stats.size(), double(c.tested_unculled) / t.stats.size(),
                 double(c.accepted) / t.stats.size(), c.rmse);
        }
  }
}

// Batches (32 VPLs at a time against ~1000), several pixels per thread (64^2 > the group
// limit), tiles cut by the sub-image edge (100 x 70 with tiles of 24 and N = 3); with the pixel
// test also lists of over 32 entries (its marks take 32 at a time) and a tile side that is not a
// power of two.
TEST(TiledGpu, BatchesAndTileShapes) {
  Scene scene = load_scene("glossy-ring");
  struct Case {
    int w, h, n;
    uint32_t tile, batch;
    const char* pixel_test = "none";
  };
  for (Case k :
       {Case{96, 64, 1, 16, 32}, Case{96, 64, 1, 64, 0}, Case{100, 70, 3, 24, 64}, Case{100, 70, 1, 7, 0},
        Case{96, 64, 1, 16, 64, "volume"}, Case{96, 64, 1, 64, 0, "volume"}, Case{100, 70, 3, 24, 0, "volume"}}) {
    FrameSettings s = small_frame(scene, k.w, k.h, 32, k.n);
    BackendOptions o;
    o["tile"] = k.tile;
    o["pixel_test"] = k.pixel_test;
    Frame t = render_stats(scene, s, "tiled", o, k.batch), u = render_stats(scene, s, "unculled");
    expect_same(t, u,
                fmt::format("{}x{} N {} tile {} batch {} pixel_test {} ({})", k.w, k.h, k.n, k.tile, k.batch,
                            k.pixel_test, t.report.dump()));
  }
}

// --tile-groups 0 runs groups of 32 x 32 sub-image pixels (32 / tile tiles a side, 4 to 16) where a
// subset has at least one VPL slot per pixel of a group, and one level below; 1 is one level, N >= 2
// groups of N; --tile 0 is 8 at N 8, but 4 where tiles of 8 would run in groups, else 16; each is
// recorded as run.
TEST(TiledGpu, TileGroupsByTheFrame) {
  Device& d = device();
  Scene scene = load_scene("glossy-ring");
  struct Case {
    int rsm, n;
    uint32_t tile, asked, ran_tile, ran_groups;
  };
  // Slots per subset: 2 lobes x rsm^2 / N^2 (rsm a multiple of N^2 here).
  for (Case k :
       {Case{64, 1, 16, 0, 16, 4}, Case{64, 8, 8, 0, 8, 0}, Case{256, 8, 8, 0, 8, 4}, Case{128, 8, 8, 0, 8, 0},
        Case{128, 8, 4, 0, 4, 0}, Case{256, 8, 4, 0, 4, 8}, Case{128, 8, 2, 0, 2, 0}, Case{256, 8, 2, 0, 2, 16},
        Case{64, 1, 16, 1, 16, 0}, Case{64, 8, 8, 3, 8, 3}, Case{256, 8, 0, 0, 4, 8}, Case{128, 8, 0, 0, 8, 0},
        Case{64, 1, 0, 0, 16, 4}, Case{32, 1, 0, 0, 16, 0}}) {
    FrameSettings s = small_frame(scene, 64, 48, k.rsm, k.n);
    FrameLayout l = frame_layout(s, scene_effects(scene));
    auto b = create_backend(d, "tiled", l, backend_options({{"tile", k.tile}, {"tile_groups", k.asked}}, l));
    std::string what = fmt::format("rsm {} N {} tile {} groups {}", k.rsm, k.n, k.tile, k.asked);
    EXPECT_EQ(b->report()["tile"], k.ran_tile) << what;
    EXPECT_EQ(b->report()["tile_groups"], k.ran_groups) << what;
  }
}

// --pixel-test auto runs the volume test where the frame has glossy VPLs and one level of
// culling, else none; volume and none run as asked; each is recorded as run.
TEST(TiledGpu, PixelTestByTheFrame) {
  Device& d = device();
  struct Case {
    const char* scene;
    int rsm;
    uint32_t groups;
    const char *asked, *ran;
  };
  // glossy-ring at RSM 256, N 8, tile 8: 32 slots a tile pixel, groups of 4 by default.
  for (Case k : {Case{"glossy-ring", 64, 0, "auto", "volume"}, Case{"cornell-box", 64, 0, "auto", "none"},
                 Case{"glossy-ring", 256, 0, "auto", "none"}, Case{"glossy-ring", 256, 1, "auto", "volume"},
                 Case{"glossy-ring", 64, 0, "none", "none"}, Case{"cornell-box", 64, 0, "volume", "volume"}}) {
    Scene scene = load_scene(k.scene);
    FrameSettings s = small_frame(scene, 64, 48, k.rsm, 8);
    FrameLayout l = frame_layout(s, scene_effects(scene));
    auto b = create_backend(d, "tiled", l,
                            backend_options({{"tile", 8}, {"tile_groups", k.groups}, {"pixel_test", k.asked}}, l));
    EXPECT_EQ(b->report()["pixel_test"], k.ran) << k.scene << " rsm " << k.rsm << " asked " << k.asked;
  }
}

// Both ways of setting the lists' bits give each other's image and counts bit for bit, and the
// unculled ones (checked at N 8, the cheapest unculled frame): one ballot per subgroup (several subgroups a word at
// subgroup size 8, several batches) and one atomic per hit, with one level and with groups of tiles (their lists in
// several batches). Auto takes the atomics on a CPU device; ballot where it cannot run is refused.
TEST(TiledGpu, BallotAndAtomicListBitsAgree) {
  Device& d = device();
  if (!d.info.subgroup_ballot) GTEST_SKIP() << d.info.name << ": no subgroup ballot with full subgroups";
  Scene scene = load_scene("glossy-ring");
  struct Case {
    int w, h, n;
    uint32_t tile, batch, groups = 1;  // one level
  };
  for (Case k : {Case{96, 64, 1, 16, 32}, Case{100, 70, 3, 24, 64}, Case{96, 64, 8, 8, 0}, Case{64, 48, 1, 8, 32, 2}}) {
    FrameSettings s = small_frame(scene, k.w, k.h, 32, k.n);
    std::string what = fmt::format("{}x{} N {} tile {} batch {} groups {}", k.w, k.h, k.n, k.tile, k.batch, k.groups);
    BackendOptions o = {{"tile", k.tile}, {"list_bits", "ballot"}, {"tile_groups", k.groups}};
    Frame ballot = render_stats(scene, s, "tiled", o, k.batch);
    o["list_bits"] = "atomic";
    Frame atomic = render_stats(scene, s, "tiled", o, k.batch);
    EXPECT_EQ(ballot.report["list_bits"], "ballot") << what;
    EXPECT_EQ(atomic.report["list_bits"], "atomic") << what;
    if (k.n == 8) expect_same(ballot, render_stats(scene, s, "unculled"), what + " ballot");
    EXPECT_EQ(rgba(ballot.shading), rgba(atomic.shading)) << what << ": ballot and atomic images differ";
    EXPECT_EQ(ballot.stats, atomic.stats) << what << ": ballot and atomic counts differ";
  }
  Frontend f = create_frontend(d, scene, small_frame(scene, 32, 32, 8, 1), scene_effects(scene));
  EXPECT_EQ(create_backend(d, "tiled", f.layout, backend_options({}, f.layout))->report()["list_bits"],
            d.info.type == "cpu" ? "atomic" : "ballot");
  try {
    create_backend(d, "tiled", f.layout,
                   backend_options({{"tile", 3}, {"list_bits", "ballot"}}, f.layout));  // 9 threads a group
    if (9 % d.info.max_subgroup_size) ADD_FAILURE() << "ballot with 9 threads a group was not refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--list-bits ballot: device " + d.info.name), std::string::npos) << e.what();
  }
}

// Pixels without geometry shade 0 and test nothing; whole empty tiles exist here.
TEST(TiledGpu, EmptyTilesAreZero) {
  Scene scene = load_scene("cornell-box");
  FrameSettings s = small_frame(scene, 128, 48, 32, 1);
  const uint32_t tile = 8;
  BackendOptions o = {{"tile", tile}};
  Frame t = render_stats(scene, s, "tiled", o);
  const FrameLayout& l = t.layout;
  size_t empty_pixels = 0, empty_tiles = 0;
  for (uint32_t ty = 0; ty < groups(l.shading_height, tile); ++ty)
    for (uint32_t tx = 0; tx < groups(l.shading_width, tile); ++tx) {
      bool empty = true;
      for (uint32_t y = ty * tile; y < std::min((ty + 1) * tile, l.shading_height); ++y)
        for (uint32_t x = tx * tile; x < std::min((tx + 1) * tile, l.shading_width); ++x) {
          size_t i = size_t(y) * l.shading_width + x;
          if (t.samples[i].pos_depth.w > 0) {
            empty = false;
            continue;
          }
          ++empty_pixels;
          EXPECT_EQ(t.shading[i], glm::vec4(0, 0, 0, 1)) << "pixel " << x << "," << y;
          EXPECT_EQ(t.stats[i], glm::uvec2(0)) << "pixel " << x << "," << y;
        }
      empty_tiles += empty;
    }
  EXPECT_GT(empty_tiles, 0u) << "the frame must have tiles without geometry";
  EXPECT_GT(empty_pixels, 0u);
}

// The GLSL test agrees with tile_cull.h: the per-VPL records of vpl_bounds.comp (view-space
// sphere, spheroid test space, xi with the VPL) equal the C++ ones to float precision, and a CPU
// recount of every pixel's list length, from the same G-buffer and records, through the C++
// mirror, equals the GPU's.
TEST(TiledGpu, GlslMatchesCpuRecount) {
  for (std::string name : {"cornell-box", "glossy-ring"})
    for (int n : {1, 4}) {
      Scene scene = load_scene(name);
      FrameSettings s = small_frame(scene, 96, 64, 32, n);
      const uint32_t tile = 16;
      // The paper's test and every list entry shaded (test_tile_culling.cpp recounts the others).
      BackendOptions o = {{"tile", tile}, {"tile_test", "aabb"}, {"pixel_test", "none"}};
      Frame t = render_stats(scene, s, "tiled", o);
      const FrameLayout& l = t.layout;
      const gpu::FrameData& f = t.data;
      ASSERT_EQ(t.spheres.size(), t.bounds.size());
      size_t spheroids = 0, records_off = 0;
      for (size_t j = 0; j < t.bounds.size(); ++j) {
        const gpu::VplBounds& b = t.bounds[j];
        auto near = [](glm::vec3 a, glm::vec3 c, float scale) { return glm::length(a - c) <= 1e-5f * scale; };
        glm::vec4 sphere = view_sphere(b, f.view);
        records_off += !near(glm::vec3(sphere), glm::vec3(t.spheres[j]), glm::length(glm::vec3(b.sphere)) + 1) ||
                       sphere.w != t.spheres[j].w;
        records_off += t.vpls[j].flux.w != vpl_xi(f.vpl.y, uint32_t(j));  // xi, with the VPL
        if (!(b.axis.w > 0)) continue;
        ++spheroids;
        TestSpace gpu_space = stored_test_space(b);
        TestSpace cpu_space = stored_test_space(with_test_space(b, f.view, glm::vec3(f.eye)));
        float scale = glm::length(cpu_space.eye) + 1 / b.shape.z;
        records_off += !near(gpu_space.eye, cpu_space.eye, scale) || !near(gpu_space.x, cpu_space.x, scale) ||
                       !near(gpu_space.y, cpu_space.y, scale) || !near(gpu_space.z, cpu_space.z, scale);
      }
      EXPECT_EQ(records_off, 0u) << name << " N " << n;
      if (name == "glossy-ring") {
        EXPECT_GT(spheroids, 0u);
      }
      size_t pixels = 0, mismatched = 0;
      for (const FrameTile& tt : frame_tiles(l, t.samples, tile, uint32_t(n))) {
        float half_z = 0.5f * (tt.z_min + tt.z_max), max2 = 0, min2 = INFINITY;
        for (size_t i : tt.pixels) {
          float d = t.samples[i].pos_depth.w;
          if (d <= half_z) max2 = std::max(max2, d);
          if (d > half_z) min2 = std::min(min2, d);
        }
        glm::vec2 depth_a = tile_depth_range(tt.z_min, max2), depth_b = tile_depth_range(min2, tt.z_max);
        bool has_b = std::isfinite(min2);
        glm::vec4 slopes = tile_slopes(tt.origin * uint32_t(n) + tt.sub, tt.last * uint32_t(n) + tt.sub + 1u,
                                       glm::uvec2(f.screen), glm::vec2(f.proj));
        TileFrustum frustum = tile_frustum(slopes);
        uint32_t in_a = 0, in_b = 0;
        uint32_t subset = tt.sub.x + n * tt.sub.y;
        for (size_t j = t.firsts[subset]; j < t.firsts[subset + 1]; ++j) {
          glm::vec4 sphere = t.spheres[j];
          if (sphere.w == 0) continue;
          glm::bvec2 hit = sphere_test(sphere, frustum, depth_a, depth_b, has_b);
          if (sphere.w < 0 && (hit.x || hit.y)) hit = ellipsoid_test(t.bounds[j], hit, slopes, depth_a, depth_b);
          in_a += hit.x, in_b += hit.y;
        }
        for (size_t i : tt.pixels) {
          ++pixels;
          mismatched += t.stats[i].x != (t.samples[i].pos_depth.w > half_z ? in_b : in_a);
        }
      }
      ASSERT_GT(pixels, 0u);
      EXPECT_EQ(mismatched, 0u) << name << " N " << n << ": of " << pixels << " pixels";
    }
}
