// Tiled culling's tighter tests: the spheroid against the sub-frustum's planes, the
// VPL's tangent plane, depth bins (2.5D culling) and the per-pixel volume test. The GLSL agrees
// with tile_cull.h on every pixel's list length (whose tests are conservative on sampled points:
// test_tile_test.cpp), and every option gives the unculled image and accepted counts bit for bit.
#include "frame_tiles.h"
#include "gpu.h"

#include <cstdio>
#include <map>
#include <tuple>
#include <fmt/core.h>

using namespace slc;
using namespace slc::test;

namespace {

// One stats frame of a backend, with what a CPU recount needs.
struct Frame {
  FrameLayout layout;
  gpu::FrameData data;
  std::vector<glm::vec4> shading;
  std::vector<glm::uvec4> stats;
  std::vector<glm::uvec2> floor;  // vpl_floor.comp: diffuse, glossy VPLs whose volume holds the pixel's point
  std::vector<uint32_t> firsts;
  std::vector<gpu::GSample> samples;
  std::vector<gpu::VplBounds> bounds;
  std::vector<glm::vec4> spheres;
  std::vector<gpu::Vpl> vpls;
  nlohmann::json report;  // the backend's, after the frame
};

Frame render_stats(const Scene& scene, const FrameSettings& s, const std::string& backend, const BackendOptions& o) {
  Device& d = device();
  uint32_t before = *d.validation_messages;
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  Frame out;
  {
    auto b = create_backend(d, backend, f.layout, backend_options(o, f.layout));
    GpuTimer timer = create_timer(d, 64);
    render_frame(d, f, *b, timer, true);
    out.report = b->report();
  }
  out.layout = f.layout;
  out.data = f.data;
  out.shading = read_shading(f);
  const glm::uvec4* stats = static_cast<const glm::uvec4*>(f.stats.data);
  out.stats.assign(stats, stats + out.shading.size());
  const glm::uvec2* floor = static_cast<const glm::uvec2*>(f.floor_counts.data);
  out.floor.assign(floor, floor + out.shading.size());
  out.firsts = read_subset_firsts(f);
  out.samples = read_samples(f);
  out.bounds = read_bounds(f);
  out.spheres = read_spheres(f);
  out.vpls = read_vpls(f);
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages while rendering with " << backend;
  return out;
}

uint64_t tested(const Frame& f) {
  uint64_t n = 0;
  for (glm::uvec4 s : f.stats) n += s.x + s.z;
  return n;
}

}  // namespace

// Every option of the tiled tests gives the unculled image and per-pixel accepted counts bit for
// bit, and never tests more than the paper's test; the pixel test tests at most as many. Groups of
// tiles (two-level culling) with the paper's tile test test at most its VPLs at every pixel.
TEST(TileCullingGpu, OptionsMatchUnculled) {
  for (std::string name : {"cornell-box", "glossy-ring"}) {
    Scene scene = load_scene(name);
    FrameSettings s = small_frame(scene, 96, 64, 32, 4);
    Frame u = render_stats(scene, s, "unculled", {});
    Frame paper = render_stats(scene, s, "tiled", {{"tile_test", "aabb"}, {"pixel_test", "none"}, {"tile_groups", 1}});
    struct Case {
      const char* test;
      uint32_t bins;
      const char* pixel;
      uint32_t groups = 1;  // one level
    };
    for (Case k : {Case{"planes", 0, "none"}, Case{"all", 0, "none"}, Case{"all", 32, "none"}, Case{"all", 8, "none"},
                   Case{"aabb", 0, "volume"}, Case{"all", 32, "volume"}, Case{"aabb", 0, "none", 4},
                   Case{"planes", 0, "volume", 3}}) {
      std::string what = fmt::format("{} tile_test {} depth_bins {} pixel_test {} tile_groups {}", name, k.test, k.bins,
                                     k.pixel, k.groups);
      Frame t = render_stats(
          scene, s, "tiled",
          {{"tile_test", k.test}, {"depth_bins", k.bins}, {"pixel_test", k.pixel}, {"tile_groups", k.groups}});
      size_t differ = 0, lost = 0, more = 0;
      for (size_t i = 0; i < t.stats.size(); ++i) {
        differ += t.shading[i] != u.shading[i];
        lost += t.stats[i].y != u.stats[i].y || t.stats[i].w != u.stats[i].w;
        more += t.stats[i].x + t.stats[i].z > paper.stats[i].x + paper.stats[i].z;
      }
      EXPECT_EQ(differ, 0u) << what << ": pixels whose shading differs from the unculled one's (bit for bit)";
      EXPECT_EQ(lost, 0u) << what << ": pixels whose accepted counts differ from the unculled ones";
      EXPECT_LE(tested(t), tested(paper)) << what;
      double candidates = t.report.at("candidate_tests_per_pixel");
      double paper_candidates = paper.report.at("candidate_tests_per_pixel");
      if (k.groups > 1 && k.test == std::string("aabb") && k.bins == 0 && k.pixel == std::string("none")) {
        EXPECT_EQ(more, 0u) << what << ": pixels testing more VPLs than the paper's one level";
      }
      printf("  %-70s tested/pixel %6.2f (paper's test %6.2f, unculled %6.2f), candidate tests/pixel %6.2f (%6.2f)\n",
             what.c_str(), double(tested(t)) / t.stats.size(), double(tested(paper)) / t.stats.size(),
             double(tested(u)) / t.stats.size(), candidates, paper_candidates);
    }
  }
}

// The floor, per pixel and lobe: a CPU recount of inside_bounds and in_front_of_vpl (the volume
// clipped by the tangent plane, which removes pairs in both scenes) over the pixel's subset gives it;
// the exact test accepts at most it (the volumes hold every accepted point) and every backend
// tests at least it (each culls with those volumes); tiled's per-pixel volume test tests exactly
// it, after testing each pixel's whole list against its point (pixel_tests_per_pixel: the lists
// of tiled without it); and it is the same whatever the backend.
TEST(TileCullingGpu, FloorLiesBetweenAcceptedAndTested) {
  for (std::string name : {"cornell-box", "glossy-ring"}) {
    Scene scene = load_scene(name);
    FrameSettings s = small_frame(scene, 96, 64, 32, 4);
    Frame u = render_stats(scene, s, "unculled", {});
    const FrameLayout& l = u.layout;
    size_t recount_off = 0, pairs = 0, clipped = 0, inside = 0, accepted = 0;
    for (uint32_t y = 0; y < l.shading_height; ++y)
      for (uint32_t x = 0; x < l.shading_width; ++x) {
        size_t i = size_t(y) * l.shading_width + x;
        glm::uvec2 cpu(0);
        uint32_t subset = x / l.sub_width + l.interleave * (y / l.sub_height);
        if (u.samples[i].pos_depth.w > 0)
          for (size_t j = u.firsts[subset]; j < u.firsts[subset + 1]; ++j, ++pairs) {
            glm::vec3 p(u.samples[i].pos_depth);
            if (!inside_bounds(u.bounds[j], p)) continue;
            if (!in_front_of_vpl(glm::vec3(u.vpls[j].pos), glm::vec3(u.vpls[j].normal), p)) {
              ++clipped;
              continue;
            }
            ++cpu[u.vpls[j].pos.w == SLC_KIND_GLOSSY];
          }
        recount_off += cpu != u.floor[i];
        inside += u.floor[i].x + u.floor[i].y, accepted += u.stats[i].y + u.stats[i].w;
      }
    EXPECT_EQ(recount_off, 0u) << name << ": pixels whose floor differs from a CPU recount (" << pairs << " pairs)";
    EXPECT_GT(inside, accepted) << name << ": the volumes are loose, so the floor is above the accepted count";
    EXPECT_GT(clipped, pairs / 1000) << name << ": pairs in a volume but behind its VPL's surface";
    struct Case {
      const char* backend;
      BackendOptions options;
      bool exact;  // tests exactly the floor
    };
    size_t covered = 0;
    for (const gpu::GSample& g : u.samples) covered += g.pos_depth.w > 0.0f;
    uint64_t list_entries = 0;  // tiled without the pixel test: every pixel's list
    for (const Case& k : {Case{"unculled", {}, false}, Case{"tiled", {{"pixel_test", "none"}}, false},
                          Case{"tiled", {{"pixel_test", "volume"}}, true}, Case{"splatting", {}, false},
                          Case{"clustered", {}, false}}) {
      std::string what = fmt::format("{} {} {}", name, k.backend, k.options.is_null() ? "" : k.options.dump());
      Frame t = k.backend == std::string("unculled") ? u : render_stats(scene, s, k.backend, k.options);
      size_t other_floor = 0, above_floor = 0, below_floor = 0, not_exact = 0;
      for (size_t i = 0; i < t.stats.size(); ++i) {
        glm::uvec2 tested(t.stats[i].x, t.stats[i].z), ok(u.stats[i].y, u.stats[i].w), floor = t.floor[i];
        other_floor += floor != u.floor[i];
        above_floor += glm::any(glm::greaterThan(ok, floor));
        below_floor += glm::any(glm::lessThan(tested, floor));
        not_exact += tested != floor;
      }
      EXPECT_EQ(other_floor, 0u) << what << ": pixels whose floor differs from unculled's";
      EXPECT_EQ(above_floor, 0u) << what << ": pixels accepting more VPLs of a lobe than their floor";
      EXPECT_EQ(below_floor, 0u) << what << ": pixels testing fewer VPLs of a lobe than their floor";
      if (k.backend == std::string("tiled") && !k.exact) list_entries = tested(t);
      if (k.exact) {
        EXPECT_EQ(not_exact, 0u) << what << ": pixels whose tested counts are not the floor";
        EXPECT_NEAR(t.report.at("pixel_tests_per_pixel").get<double>() * double(covered), double(list_entries), 0.5)
            << what << ": the pixel test's entries are not the lists' (those tiled without it tests)";
      }
      printf("  %-60s tested/pixel %6.2f, floor %6.2f, accepted %6.2f\n", what.c_str(),
             double(tested(t)) / t.stats.size(), double(inside) / t.stats.size(), double(accepted) / t.stats.size());
    }
  }
}

// The GLSL tests agree with tile_cull.h: vpl_bounds.comp's view-space records equal the C++
// ones to float precision, and a CPU recount of every pixel's list length through
// candidate_test, with the tile's depth bins, equals the GPU's, for each test and bin count; with
// groups of tiles, the tiles cull the lists a CPU recount of tile_group_cull.comp gives (the
// group's depth range, the tests but the slab's), and the candidate tests per pixel that the
// backend reports equal the recount's.
TEST(TileCullingGpu, GlslMatchesCpuRecount) {
  for (std::string name : {"cornell-box", "glossy-ring"}) {
    Scene scene = load_scene(name);
    FrameSettings s = small_frame(scene, 96, 64, 32, 4);
    const uint32_t tile = 8, n = 4;
    struct Case {
      const char* test;
      uint32_t tests, bins, groups;
    };
    for (Case k :
         {Case{"planes", kAllTileTests & ~uint32_t(SLC_TILE_TEST_AABB), 0, 1}, Case{"all", kAllTileTests, 16, 2}}) {
      Frame t = render_stats(scene, s, "tiled",
                             {{"tile", tile},
                              {"tile_test", k.test},
                              {"depth_bins", k.bins},
                              {"pixel_test", "none"},
                              {"tile_groups", k.groups}});
      const FrameLayout& l = t.layout;
      const gpu::FrameData& f = t.data;
      size_t records_off = 0;
      for (size_t j = 0; j < t.bounds.size(); ++j) {
        const gpu::VplBounds& b = t.bounds[j];
        gpu::VplBounds cpu = with_view_planes(b, f.view, glm::vec3(t.vpls[j].pos), glm::vec3(t.vpls[j].normal));
        auto near = [](glm::vec4 a, glm::vec4 c) { return glm::length(a - c) <= 1e-5f * (glm::length(c) + 1); };
        records_off += !near(b.view_axis, cpu.view_axis) || !near(b.view_minor, cpu.view_minor) ||
                       !near(b.view_plane, cpu.view_plane);
      }
      EXPECT_EQ(records_off, 0u) << name << " " << k.test;
      // The groups' lists, by sub-image and group origin: each VPL of the subset its group keeps.
      uint64_t candidate_tests = 0;
      std::map<std::tuple<uint32_t, uint32_t, uint32_t>, std::vector<uint32_t>> lists;
      auto key = [&](glm::uvec2 sub, glm::uvec2 origin) {
        glm::uvec2 g = origin / (tile * k.groups);
        return std::tuple(sub.x + n * sub.y, g.x, g.y);
      };
      bool two_level = k.groups > 1;
      if (two_level)
        for (const FrameTile& g : frame_tiles(l, t.samples, tile * k.groups, n)) {
          TileCulling c{};
          c.frustum = tile_frustum(
              tile_slopes(g.origin * n + g.sub, g.last * n + g.sub + 1u, glm::uvec2(f.screen), glm::vec2(f.proj)));
          c.depth_a = tile_depth_range(g.z_min, g.z_max);
          uint32_t subset = g.sub.x + n * g.sub.y;
          std::vector<uint32_t>& list = lists[key(g.sub, g.origin)];
          for (uint32_t j = t.firsts[subset]; j < t.firsts[subset + 1]; ++j, ++candidate_tests)
            if (candidate_test(t.spheres[j], t.bounds[j], c, k.tests & ~uint32_t(SLC_TILE_TEST_SLAB), 0).x)
              list.push_back(j);
        }
      size_t pixels = 0, mismatched = 0;
      for (const FrameTile& tt : frame_tiles(l, t.samples, tile, n)) {
        float half_z = 0.5f * (tt.z_min + tt.z_max), max2 = 0, min2 = INFINITY;
        TileCulling c{};
        c.z_min = tt.z_min, c.bin_scale = depth_bin_scale(tt.z_min, tt.z_max, k.bins);
        // The slab's normal: the tile's first pixel's (0: no geometry there, no slab).
        const gpu::GSample& first = t.samples[size_t(tt.sub.y * l.sub_height + tt.origin.y) * l.shading_width +
                                              tt.sub.x * l.sub_width + tt.origin.x];
        c.slab_n = first.pos_depth.w > 0 ? glm::vec3(first.normal_mat) : glm::vec3(0);
        c.slab_a = c.slab_b = glm::vec2(INFINITY, -INFINITY);
        for (size_t i : tt.pixels) {
          float d = t.samples[i].pos_depth.w;
          uint32_t bin = k.bins ? 1u << depth_bin(d, tt.z_min, c.bin_scale, k.bins) : 0u;
          float along = glm::dot(c.slab_n, glm::vec3(t.samples[i].pos_depth));
          glm::vec2& slab = d <= half_z ? c.slab_a : c.slab_b;
          slab = glm::vec2(std::min(slab.x, along), std::max(slab.y, along));
          if (d <= half_z)
            max2 = std::max(max2, d), c.bins_a |= bin;
          else
            min2 = std::min(min2, d), c.bins_b |= bin;
        }
        c.depth_a = tile_depth_range(tt.z_min, max2), c.depth_b = tile_depth_range(min2, tt.z_max);
        c.has_b = std::isfinite(min2);
        if (!c.has_b) c.slab_b = glm::vec2(0);
        c.frustum = tile_frustum(
            tile_slopes(tt.origin * n + tt.sub, tt.last * n + tt.sub + 1u, glm::uvec2(f.screen), glm::vec2(f.proj)));
        uint32_t in_a = 0, in_b = 0, subset = tt.sub.x + n * tt.sub.y;
        std::vector<uint32_t> list;
        for (uint32_t j = t.firsts[subset]; j < t.firsts[subset + 1] && !two_level; ++j) list.push_back(j);
        if (two_level) list = lists.at(key(tt.sub, tt.origin));
        for (uint32_t j : list) {
          glm::bvec2 hit = candidate_test(t.spheres[j], t.bounds[j], c, k.tests, k.bins);
          in_a += hit.x, in_b += hit.y;
        }
        candidate_tests += list.size();
        for (size_t i : tt.pixels) {
          ++pixels;
          mismatched += t.stats[i].x + t.stats[i].z != (t.samples[i].pos_depth.w > half_z ? in_b : in_a);
        }
      }
      ASSERT_GT(pixels, 0u);
      std::string what = fmt::format("{} {} bins {} groups {}", name, k.test, k.bins, k.groups);
      EXPECT_EQ(mismatched, 0u) << what << ": of " << pixels << " pixels";
      EXPECT_DOUBLE_EQ(t.report.at("candidate_tests_per_pixel"), double(candidate_tests) / double(pixels)) << what;
    }
  }
}
