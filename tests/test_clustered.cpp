// Clustered backend: the cluster lists are conservative against the exact volume test
// (spheres, spheroids down to needles, volumes around and behind the camera), the image and the
// accepted counts equal the unculled estimate's (also over several batches), the result is
// deterministic, and the memory stays bounded at 1920 x 1080; for both assignments of volumes to froxels
// (the conservative raster of proxies, and cluster_cull.comp).
#include "clustered/clustered.h"
#include "error.h"
#include "frontend.h"
#include "gpu.h"
#include "volumes.h"
#include "slc_math.h"
#include "vpl_records.h"

#include <glm/gtc/matrix_transform.hpp>
#include <cstring>
#include <fmt/core.h>
#include <random>

namespace {

using namespace slc;
using slc::test::sphere_volume;
using slc::test::spheroid_volume;

struct Rng {
  std::mt19937 g;
  explicit Rng(uint32_t seed) : g(seed) {}
  float u() { return std::uniform_real_distribution<float>(0, 1)(g); }
  float range(float lo, float hi) { return lo + (hi - lo) * u(); }
  float log_range(float lo, float hi) { return lo * std::pow(hi / lo, u()); }
  glm::vec3 unit() {
    float z = 2 * u() - 1, phi = 6.2831853f * u(), s = std::sqrt(std::max(0.0f, 1 - z * z));
    return {s * std::cos(phi), s * std::sin(phi), z};
  }
  glm::vec3 ball() {  // strictly inside the unit ball
    for (;;) {
      glm::vec3 p(range(-1, 1), range(-1, 1), range(-1, 1));
      if (glm::dot(p, p) < 0.998f) return p;
    }
  }
};

glm::vec3 volume_point(const gpu::VplBounds& b, glm::vec3 u) {
  if (b.axis.w == 0) return glm::vec3(b.sphere) + b.sphere.w * u;
  glm::vec3 t1 = glm::normalize(glm::vec3(b.m1)), t2 = glm::normalize(glm::vec3(b.m2));
  return glm::vec3(b.sphere) + glm::vec3(b.axis) * (b.shape.x * u.x) + t1 * (b.shape.y * u.y) + t2 * (b.shape.z * u.z);
}

Buffer host_buffer(Device& d, const void* data, size_t size) {
  Buffer b = create_buffer(d, "test.host", std::max<size_t>(size, 16), true);
  memset(b.data, 0, b.size);
  if (data) memcpy(b.data, data, size);
  return b;
}

// Runs the clustered backend alone on hand-made volumes (ASSIGN raster with CONSERVATIVE, or
// compute), then checks its lists against an exact CPU oracle: every cluster that holds a point of
// a volume (sampled in the froxel, or sampled in the volume and located by its projection) must
// list the VPL.
void check_assignment(const std::string& conservative, const std::string& assign = "raster") {
  Device& d = test::device();
  const uint32_t width = 90, height = 60, n = 4;
  BackendOptions options;
  options["cluster_tile"] = 4;
  options["cluster_slices"] = 16;
  options["conservative"] = conservative;
  options["cluster_assign"] = assign;
  FrameLayout layout;
  layout.interleave = n;
  layout.sub_width = (width + n - 1) / n, layout.sub_height = (height + n - 1) / n;
  layout.shading_width = layout.sub_width * n, layout.shading_height = layout.sub_height * n;

  glm::vec3 eye(0.3f, 0.2f, 4), target(0, 0, 0);
  float near = 0.1f, far = 30, fovy = glm::radians(50.0f), aspect = float(width) / height;
  gpu::FrameData f{};
  f.view = glm::lookAt(eye, target, glm::vec3(0, 1, 0));
  f.proj = glm::vec4(std::tan(fovy / 2) * aspect, std::tan(fovy / 2), near, far);
  f.eye = glm::vec4(eye, 0);
  f.screen = glm::uvec4(width, height, n, 0);
  f.shading = glm::uvec4(layout.shading_width, layout.shading_height, layout.sub_width, layout.sub_height);
  glm::mat4 to_world = glm::inverse(f.view);
  glm::vec3 forward = glm::normalize(target - eye);

  Rng rng(7);
  std::vector<gpu::VplBounds> bounds;
  for (int i = 0; i < 96; ++i) {
    int kind = i % 6;
    glm::vec3 c = target + glm::vec3(rng.range(-2.5f, 2.5f), rng.range(-2, 2), rng.range(-3, 3));
    float r = rng.log_range(0.03f, 2.5f);
    if (kind == 4) c = eye + rng.range(-0.5f, 0.5f) * rng.unit(), r = rng.range(0.6f, 3);  // around the camera
    if (kind == 5) c = eye - forward * rng.range(0.5f, 4) + 0.5f * rng.unit(), r = rng.range(0.1f, 2);  // behind it
    if (i == 11) c = eye + forward * 0.12f, r = 0.05f;  // cut by the near plane
    if (kind == 1 || kind == 2 || kind == 3) {
      float alpha = kind == 1 ? 1e-3f : kind == 2 ? rng.log_range(0.01f, 0.3f) : rng.range(0.3f, 1);
      float a = rng.log_range(0.2f, 6), b = a * 2 * alpha / (1 + alpha * alpha);
      bounds.push_back(spheroid_volume(c, rng.unit(), a, b));
    } else {
      bounds.push_back(sphere_volume(c, r));
    }
  }
  bounds.push_back(gpu::VplBounds{});  // reaches nothing
  // The per-frame records, as vpl_bounds.comp stores them (no VPL surface: a zero tangent plane,
  // which keeps every point), and the view spheres.
  std::vector<glm::vec4> spheres;
  for (gpu::VplBounds& b : bounds) {
    if (b.sphere.w > 0)
      b = with_view_planes(with_test_space(b, f.view, eye), f.view, glm::vec3(b.sphere), glm::vec3(0));
    spheres.push_back(view_sphere(b, f.view));
  }
  layout.vpl_slots = uint32_t(bounds.size());
  f.vpl = glm::uvec4(layout.vpl_slots, 1, 0, 0);

  size_t pixels = size_t(layout.shading_width) * layout.shading_height;
  // Subset-major storage (config.h): subset s holds VPLs [first(s), first(s + 1)).
  std::vector<uint32_t> counts(SLC_COUNT_SUBSETS + n * n + 1, 0);
  counts[0] = layout.vpl_slots;
  auto first = [&](uint32_t s) { return uint32_t(uint64_t(s) * layout.vpl_slots / (n * n)); };
  auto subset_of = [&](size_t j) {
    uint32_t s = 0;
    while (first(s + 1) <= j) ++s;
    return s;
  };
  for (uint32_t s = 0; s <= n * n; ++s) counts[SLC_COUNT_SUBSETS + s] = first(s);
  gpu::Material material{};
  Buffer frame = host_buffer(d, &f, sizeof f), samples = host_buffer(d, nullptr, pixels * sizeof(gpu::GSample));
  Buffer materials = host_buffer(d, &material, sizeof material);
  Buffer vpls = host_buffer(d, nullptr, bounds.size() * sizeof(gpu::Vpl));
  Buffer bounds_buf = host_buffer(d, bounds.data(), bounds.size() * sizeof(gpu::VplBounds));
  Buffer sphere_buf = host_buffer(d, spheres.data(), spheres.size() * sizeof(glm::vec4));
  Buffer count_buf = host_buffer(d, counts.data(), counts.size() * sizeof(uint32_t));
  Buffer shading = host_buffer(d, nullptr, pixels * 16), stats = host_buffer(d, nullptr, pixels * 16);

  uint32_t before = *d.validation_messages;
  BackendOptions resolved = backend_options(options, layout);
  std::unique_ptr<Backend> backend = create_clustered(d, layout, resolved);
  GpuTimer timer = create_timer(d, 8);
  VkCommandBuffer cmd = begin_commands(d);
  timer_reset(cmd, timer);
  backend->record(cmd, {frame, samples, materials, vpls, bounds_buf, sphere_buf, count_buf, shading, stats}, timer,
                  false);
  submit_and_wait(d);
  std::vector<std::vector<uint32_t>> lists = read_cluster_lists(d, *backend);
  nlohmann::json report = backend->report();
  EXPECT_EQ(*d.validation_messages, before);
  EXPECT_EQ(report["assign"], assign);
  if (assign == "raster") {
    EXPECT_EQ(report["conservative"], conservative);
  }

  ClusterGrid grid = cluster_grid(layout, resolved);
  ASSERT_EQ(lists.size(), grid.clusters());
  std::vector<std::vector<bool>> has(bounds.size(), std::vector<bool>(grid.clusters(), false));
  for (size_t c = 0; c < lists.size(); ++c) {
    uint32_t s = uint32_t(c / (grid.tiles_x * grid.tiles_y * grid.slices));
    for (uint32_t& rank : lists[c]) {
      ASSERT_LT(first(s) + rank, first(s + 1)) << "a rank beyond its subset in cluster " << c;
      rank += first(s);  // the VPL
    }
    for (size_t i = 0; i < lists[c].size(); ++i) {
      ASSERT_LT(lists[c][i], bounds.size());
      has[lists[c][i]][c] = true;
      if (i) {
        EXPECT_LT(lists[c][i - 1], lists[c][i]) << "list of cluster " << c << " is not sorted";
      }
    }
  }
  EXPECT_TRUE(std::none_of(has.back().begin(), has.back().end(), [](bool b) { return b; }));

  float tile = float(options["cluster_tile"].get<uint32_t>()), side = tile * n;
  // Raster: a tile's clusters cover its whole footprint of N T screen pixels a side, whichever
  // subset. Compute: what shading needs, the pixels of the cluster's subset (screen pixel u N + sub
  // of sub-image pixel u).
  bool any_pixel = assign == "raster";
  auto own_pixel = [&](float x, float y, uint32_t subset) {
    return any_pixel || (uint32_t(x) % n == subset % n && uint32_t(y) % n == subset / n);
  };
  auto slice_depth = [&](float k) { return near * std::pow(far / near, k / grid.slices); };
  size_t required = 0, missing = 0;
  auto require = [&](size_t j, size_t c, glm::vec3 p) {
    ++required;
    if (!has[j][c] && ++missing <= 10)
      ADD_FAILURE() << "VPL " << j << " (kind " << j % 6 << ") missing from cluster " << c << " at point (" << p.x
                    << ", " << p.y << ", " << p.z << ")";
  };
  const int s = 5;
  for (size_t j = 0; j + 1 < bounds.size(); ++j) {
    uint32_t subset = subset_of(j);
    // Froxel samples: cell centres of an s^3 grid over the tile's screen footprint and the slice.
    for (uint32_t ty = 0; ty < grid.tiles_y; ++ty)
      for (uint32_t tx = 0; tx < grid.tiles_x; ++tx)
        for (uint32_t k = 0; k < grid.slices; ++k) {
          size_t c = grid.index(subset, tx, ty, k);
          if (has[j][c]) continue;
          for (int a = 0; a < s * s * s; ++a) {
            float x = (tx + (a % s + 0.5f) / s) * side, y = (ty + (a / s % s + 0.5f) / s) * side;
            if (!any_pixel) {  // the same cell of the sub-image tile, in the subset's screen pixels
              float u = (tx + (a % s + 0.5f) / s) * tile, v = (ty + (a / s % s + 0.5f) / s) * tile;
              x = std::floor(u) * n + subset % n + (u - std::floor(u));
              y = std::floor(v) * n + subset / n + (v - std::floor(v));
            }
            if (x >= width || y >= height) continue;
            float z = slice_depth(k + (a / (s * s) + 0.5f) / s);
            glm::vec3 view((2 * x / width - 1) * f.proj.x * z, -(2 * y / height - 1) * f.proj.y * z, -z);
            glm::vec3 p(to_world * glm::vec4(view, 1));
            if (inside_bounds(bounds[j], p)) {
              require(j, c, p);
              break;
            }
          }
        }
    // Volume samples, located by their projection.
    for (int a = 0; a < (any_pixel ? 4000 : 4000 * int(n * n)); ++a) {  // as many in the subset's pixels
      glm::vec3 u = a < 64 ? glm::vec3(rng.range(-0.998f, 0.998f), 0, 0) : rng.ball();
      glm::vec3 p = volume_point(bounds[j], u);
      if (!inside_bounds(bounds[j], p)) continue;
      glm::vec3 view(f.view * glm::vec4(p, 1));
      float z = -view.z;
      if (!(z > near * 1.001f) || z > far) continue;
      float x = (view.x / (z * f.proj.x) + 1) * 0.5f * width, y = (-view.y / (z * f.proj.y) + 1) * 0.5f * height;
      if (!(x >= 0 && x < width && y >= 0 && y < height) || !own_pixel(x, y, subset)) continue;
      uint32_t k =
          std::min(uint32_t(std::floor(std::log(z / near) / std::log(far / near) * grid.slices)), grid.slices - 1);
      require(j, grid.index(subset, uint32_t(x / side), uint32_t(y / side), k), p);
    }
  }
  EXPECT_EQ(missing, 0u) << "of " << required << " required (VPL, cluster) pairs";
  EXPECT_GT(required, 1000u);
  std::printf("[ %s ] %zu required (VPL, cluster) pairs, %llu list entries\n",
              (assign == "raster" ? conservative : assign).c_str(), required,
              (unsigned long long)report["list_entries"]);
}

TEST(Clustered, AssignmentIsConservativeEmulated) {
  if (!test::device().info.geometry_shader) GTEST_SKIP() << test::device().info.name << ": no geometry shaders";
  check_assignment("emulated");
}

TEST(Clustered, AssignmentIsConservativeVertexPulling) { check_assignment("vertex"); }

TEST(Clustered, AssignmentIsConservativeCompute) { check_assignment("auto", "compute"); }

// Vertex pulling dilates as the geometry shader does (shaders/clustered/cluster_dilate.glsl) and draws the
// same triangles: the same fragments, so the same lists, counts and image, bit for bit.
TEST(Clustered, VertexPullingEqualsEmulation) {
  if (!test::device().info.geometry_shader) GTEST_SKIP() << test::device().info.name << ": no geometry shaders";
  Scene scene = load_scene("glossy-ring", "");
  FrameSettings s = test::small_frame(scene, 96, 64, 32, 4);
  BackendOptions options{{"cluster_tile", 4}, {"conservative", "emulated"}};
  Rendered emulated = test::render_checked(scene, s, "clustered", options);
  options["conservative"] = "vertex";
  Rendered pulled = test::render_checked(scene, s, "clustered", options);
  EXPECT_EQ(pulled.report["conservative"], "vertex");
  EXPECT_EQ(pulled.report["list_entries"], emulated.report["list_entries"]);
  EXPECT_EQ(pulled.counts.all, emulated.counts.all) << "per-pixel counts differ";
  EXPECT_EQ(pulled.indirect, emulated.indirect) << "images differ";
}

TEST(Clustered, AssignmentIsConservativeExtension) {
  if (!test::device().conservative_raster) GTEST_SKIP() << "no VK_EXT_conservative_rasterization";
  check_assignment("ext");
}

TEST(Clustered, ExtensionWithoutDeviceSupportIsAnError) {
  if (test::device().conservative_raster) GTEST_SKIP() << "the device has the extension";
  FrameLayout layout{96, 64, 96, 64, 1, 64};
  BackendOptions options;
  options["conservative"] = "ext";
  EXPECT_THROW(create_clustered(test::device(), layout, backend_options(options, layout)), Error);
}

struct Case {
  std::string scene;
  int interleave;
  bool sphere_bounds;
  std::string assign = "raster";
};

class ClusteredImage : public testing::TestWithParam<Case> {};

TEST_P(ClusteredImage, EqualsUnculled) {
  const Case& c = GetParam();
  Scene scene = load_scene(c.scene, "");
  FrameSettings s = test::small_frame(scene, 96, 64, 32, c.interleave);
  s.bounds = c.sphere_bounds ? SLC_BOUNDS_SPHERE : SLC_BOUNDS_ELLIPSOID;
  BackendOptions options;
  options["cluster_tile"] = c.interleave == 1 ? 16 : 4;
  options["cluster_assign"] = c.assign;
  Rendered unculled = test::render_checked(scene, s, "unculled");
  Rendered clustered = test::render_checked(scene, s, "clustered", options);
  EXPECT_TRUE(test::all_finite(clustered.indirect));
  double err = test::relative_rmse(clustered.indirect, unculled.indirect);
  EXPECT_LT(err, 1e-5);
  ASSERT_EQ(clustered.counts.all.size(), unculled.counts.all.size());
  size_t differ = 0;
  for (size_t i = 2; i < clustered.counts.all.size(); i += 4)
    differ += clustered.counts.all[i] != unculled.counts.all[i];
  EXPECT_EQ(differ, 0u) << "pixels whose accepted count differs from unculled";
  EXPECT_LT(clustered.stats.all.vpls_per_pixel, unculled.stats.all.vpls_per_pixel);
  EXPECT_EQ(clustered.report["assign"], c.assign);
  std::printf("[ %s N=%d %s ] rel rmse %.3g, VPLs/pixel %.1f (unculled %.1f), %s\n", c.scene.c_str(), c.interleave,
              c.sphere_bounds ? "sphere" : "ellipsoid", err, clustered.stats.all.vpls_per_pixel,
              unculled.stats.all.vpls_per_pixel, clustered.report.dump().c_str());
}

INSTANTIATE_TEST_SUITE_P(Scenes, ClusteredImage,
                         testing::Values(Case{"cornell-box", 1, false}, Case{"cornell-box", 8, false},
                                         Case{"glossy-ring", 1, false}, Case{"glossy-ring", 8, false},
                                         Case{"glossy-ring", 1, true}, Case{"glossy-ring", 8, true},
                                         Case{"cornell-box", 8, false, "compute"},
                                         Case{"glossy-ring", 1, false, "compute"},
                                         Case{"glossy-ring", 8, true, "compute"}),
                         [](const testing::TestParamInfo<Case>& i) {
                           std::string name = i.param.scene + "_n" + std::to_string(i.param.interleave) +
                                              (i.param.sphere_bounds ? "_sphere" : "_ellipsoid") +
                                              (i.param.assign == "raster" ? "" : "_" + i.param.assign);
                           for (char& ch : name)
                             if (ch == '-') ch = '_';
                           return name;
                         });

TEST(Clustered, SameSeedSameImage) {
  Scene scene = load_scene("glossy-ring", "");
  FrameSettings s = test::small_frame(scene, 96, 64, 32, 8);
  BackendOptions options;
  options["cluster_tile"] = 4;
  Rendered a = test::render_checked(scene, s, "clustered", options);
  Rendered b = test::render_checked(scene, s, "clustered", options);
  ASSERT_EQ(a.indirect.size(), b.indirect.size());
  EXPECT_EQ(memcmp(a.indirect.data(), b.indirect.data(), a.indirect.size() * sizeof(float)), 0);
}

// One stats frame of the clustered backend with BATCH VPLs per batch (0: the default) or of the
// unculled loop: the shading layout's sums and (tested, accepted) counts.
struct StatsFrame {
  std::vector<glm::vec4> shading;
  std::vector<glm::uvec4> stats;  // per lobe: tested, accepted
  nlohmann::json report;
};

StatsFrame stats_frame(const Scene& scene, const FrameSettings& s, const std::string& backend, uint32_t batch,
                       const BackendOptions& options) {
  Device& d = test::device();
  uint32_t before = *d.validation_messages;
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  StatsFrame out;
  {
    BackendOptions resolved = backend_options(options, f.layout);
    auto b = backend == "clustered" ? create_clustered(d, f.layout, resolved, batch)
                                    : create_backend(d, backend, f.layout, resolved);
    GpuTimer timer = create_timer(d, kFrameTimedPasses);
    render_frame(d, f, *b, timer, true);
    out.report = b->report();
  }
  out.shading = read_shading(f);
  const glm::uvec4* stats = static_cast<const glm::uvec4*>(f.stats.data);
  out.stats.assign(stats, stats + out.shading.size());
  f = Frontend{};  // its destruction is checked too
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages while rendering with " << backend;
  return out;
}

// Subsets of ~1000 VPLs (N = 1) or ~110 (N = 3) in batches of 32 or 64: the sums carried from
// batch to batch give the unculled image bit for bit, and the accepted counts per pixel.
TEST(Clustered, BatchesEqualUnculled) {
  Scene scene = load_scene("glossy-ring", "");
  struct Case {
    int n;
    uint32_t batch;
    std::string assign = "raster";
  };
  for (Case k : {Case{1, 32}, Case{3, 64}, Case{3, 0}, Case{3, 64, "compute"}}) {
    FrameSettings s = test::small_frame(scene, 96, 64, 32, k.n);
    BackendOptions options;
    options["cluster_tile"] = 4;
    options["cluster_assign"] = k.assign;
    StatsFrame c = stats_frame(scene, s, "clustered", k.batch, options);
    StatsFrame u = stats_frame(scene, s, "unculled", 0, options);
    std::string what = fmt::format("N {} batch {} ({})", k.n, k.batch, c.report.dump());
    if (k.batch) {
      EXPECT_GT(c.report["batches"].get<uint32_t>(), 1u) << what;
    }
    ASSERT_EQ(c.shading.size(), u.shading.size());
    EXPECT_EQ(memcmp(c.shading.data(), u.shading.data(), c.shading.size() * sizeof(glm::vec4)), 0) << what;
    size_t lost = 0, more_tested = 0;
    uint64_t tested = 0, tested_unculled = 0;
    for (size_t i = 0; i < c.stats.size(); ++i) {
      lost += c.stats[i].y != u.stats[i].y || c.stats[i].w != u.stats[i].w;
      more_tested += c.stats[i].x > u.stats[i].x || c.stats[i].z > u.stats[i].z;
      tested += c.stats[i].x + c.stats[i].z, tested_unculled += u.stats[i].x + u.stats[i].z;
    }
    EXPECT_EQ(lost, 0u) << what << ": pixels whose accepted count differs from unculled";
    EXPECT_EQ(more_tested, 0u) << what << ": pixels testing more VPLs than the unculled loop";
    EXPECT_LT(tested, tested_unculled) << what;
  }
}

// 1920 x 1080 at RSM 256, the default interleave and grid: the masks stay within the budget.
TEST(Clustered, MemoryIsBoundedAtFullHd) {
  FrameLayout layout{1920, 1080, 240, 135, 8, 256 * 256 * 2};
  std::unique_ptr<Backend> b = create_clustered(test::device(), layout, backend_options({}, layout));
  EXPECT_LE(b->memory_bytes(), 16u << 20);
  FrameLayout plain{1920, 1080, 1920, 1080, 1, 256 * 256 * 2};
  std::unique_ptr<Backend> p = create_clustered(test::device(), plain, backend_options({}, plain));
  EXPECT_LE(p->memory_bytes(), 16u << 20);
}

}  // namespace
