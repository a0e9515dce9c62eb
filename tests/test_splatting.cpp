// Splatting backend: the splatted image and accepted counts equal the unculled
// estimate's, the proxy mesh circumscribes the unit sphere, and nothing is lost or counted
// twice with the camera inside volumes or volumes behind it (near-plane clipping).
#include "frontend.h"
#include "gpu.h"
#include "slc_math.h"
#include "splatting/splatting.h"

#include <algorithm>
#include <fmt/core.h>
#include <random>

namespace {

using namespace slc;
using namespace slc::test;

// Same frame through splatting and unculled: image, and per pixel VPLs accepted (exact) and
// tested (at most the subset's VPLs, since a pixel sees each VPL at most once), and, where CULLS,
// fewer VPLs tested per pixel on average than unculled: the volumes cull.
void expect_same_as_unculled(const Scene& scene, const FrameSettings& s, const std::string& what, bool culls = true) {
  SCOPED_TRACE(what);
  Rendered splat = render_checked(scene, s, "splatting");
  Rendered unculled = render_checked(scene, s, "unculled");
  ASSERT_TRUE(all_finite(splat.indirect));
  EXPECT_GT(splat.stats.covered_pixels, 0u);
  EXPECT_LT(relative_rmse(splat.indirect, unculled.indirect), 1e-5);
  size_t mismatched = 0, over_tested = 0;
  double accepted = 0;
  for (auto lobe : {&CountImages::diffuse, &CountImages::glossy}) {  // each lobe on its own
    const std::vector<float>&a = splat.counts.*lobe, &b = unculled.counts.*lobe;
    ASSERT_EQ(a.size(), b.size());
    for (size_t p = 0; p < a.size(); p += 4) {
      mismatched += a[p + 2] != b[p + 2];
      over_tested += a[p] < a[p + 2] || a[p] > b[p];
      accepted += b[p + 2];
    }
  }
  EXPECT_EQ(mismatched, 0u) << "pixels whose accepted count differs from unculled";
  EXPECT_EQ(over_tested, 0u) << "pixels with tested < accepted or more tests than VPLs";
  EXPECT_GT(accepted, 0) << "a test that accepts nothing checks nothing";
  if (culls) EXPECT_LT(splat.stats.all.vpls_per_pixel, unculled.stats.all.vpls_per_pixel) << "splatting culls nothing";
}

TEST(Splatting, EqualsUnculled) {
  for (const char* name : {"cornell-box", "glossy-ring"}) {
    Scene scene = load_scene(name);
    for (int n : {1, 8})
      for (bool sphere : {false, true}) {
        FrameSettings s = small_frame(scene, 94, 62, 32, n);  // not a multiple of 8: partial sub-images
        s.bounds = sphere ? SLC_BOUNDS_SPHERE : SLC_BOUNDS_ELLIPSOID;
        expect_same_as_unculled(scene, s, fmt::format("{} N={} {}", name, n, sphere ? "sphere" : "ellipsoid"));
      }
  }
}

TEST(Splatting, EqualsUnculledFixedRange) {
  Scene scene = load_scene("glossy-ring");
  FrameSettings s = small_frame(scene, 94, 62, 32, 8);
  s.fixed_range = true;
  expect_same_as_unculled(scene, s, "glossy-ring fixed range");
}

// alpha -> 0: needle spheroids (b / a ~ alpha), the hard case for the proxy's float transform and,
// under a pixel wide, for the rasterizer's sub-pixel snapping (the proxy's dilation): the
// roughness-plane needles missed a pixel on SwiftShader (4 sub-pixel bits) before it. (On the
// plane alpha 1e-4 reaches the scene ball, so the ring takes that one.) The plane's needles, a
// dilated pixel wide and as long as the frame, cover nearly all of it (6.99 of its 7.01 VPLs/px
// with the proxy about the spheroid's arbitrary frame, 7.01 about the plane of incidence): there
// the proxies' orientation, not the volume, decides whether a pixel is culled, so it is not asserted.
TEST(Splatting, EqualsUnculledNeedleSpheroids) {
  for (auto [name, alpha] : {std::pair{"glossy-ring", 1e-4f}, std::pair{"roughness-plane", 1e-3f},
                             std::pair{"roughness-plane-beckmann", 1e-3f}}) {
    Scene scene = load_scene(name);
    for (auto& m : scene.materials)
      if (std::max({m.f0.x, m.f0.y, m.f0.z}) > 0) m.alpha = alpha;
    expect_same_as_unculled(scene, small_frame(scene, 70, 46, 24, 8), fmt::format("{} alpha {}", name, alpha),
                            std::string(name) == "glossy-ring");
  }
}

TEST(Splatting, ProxyMeshCircumscribesUnitSphere) {
  SplatProxy proxy = splat_proxy_mesh();
  ASSERT_EQ(proxy.indices.size() % 3, 0u);
  ASSERT_GE(proxy.indices.size(), 3u * 20);
  std::vector<glm::vec4> mesh;
  for (uint32_t i : proxy.indices) {
    ASSERT_LT(i, proxy.vertices.size());
    mesh.push_back(proxy.vertices[i]);
  }
  struct Plane {
    glm::dvec3 n;
    double d;
  };
  std::vector<Plane> planes;
  for (size_t i = 0; i < mesh.size(); i += 3) {
    glm::dvec3 a(mesh[i]), b(mesh[i + 1]), c(mesh[i + 2]);
    glm::dvec3 n = glm::normalize(glm::cross(b - a, c - a));
    double d = glm::dot(n, a);
    EXPECT_GE(d, 1.0) << "face " << i / 3 << " cuts into the unit sphere (or winds inwards)";
    EXPECT_EQ(mesh[i].w, 1.0f);
    planes.push_back({n, d});
  }
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  size_t outside = 0;
  for (int k = 0; k < 100000; ++k) {
    glm::dvec3 p = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
    for (const Plane& f : planes) outside += glm::dot(f.n, p) > f.d;
  }
  EXPECT_EQ(outside, 0u);
  // Convex and closed: every vertex lies on or behind every face plane.
  for (const Plane& f : planes)
    for (const glm::vec4& v : proxy.vertices) EXPECT_LE(glm::dot(f.n, glm::dvec3(v)), f.d * (1 + 1e-6));
}

// VPLs of a frame as the front end computes them: how many volumes contain the eye, and how
// many VPLs with a volume lie behind the camera.
struct Situation {
  uint32_t vpls = 0, eye_inside = 0, behind = 0;
};
Situation situation(const Scene& scene, const FrameSettings& s) {
  Device& d = device();
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  GpuTimer timer = create_timer(d, 16);
  Buffer vpls = create_buffer(d, "test.vpls", f.vpls.size, true),
         bounds = create_buffer(d, "test.bounds", f.bounds.size, true);
  VkCommandBuffer cmd = begin_commands(d);
  timer_reset(cmd, timer);
  record_front(cmd, f, timer);
  copy_buffer(cmd, f.vpls, vpls, f.vpls.size);
  copy_buffer(cmd, f.bounds, bounds, f.bounds.size);
  submit_and_wait(d);
  Situation o;
  o.vpls = read_counts(f).vpls;
  glm::vec3 eye(f.data.eye), forward = f.camera_forward;
  for (uint32_t j = 0; j < o.vpls; ++j) {
    const gpu::VplBounds& b = static_cast<const gpu::VplBounds*>(bounds.data)[j];
    const gpu::Vpl& v = static_cast<const gpu::Vpl*>(vpls.data)[j];
    if (!(b.sphere.w > 0)) continue;
    o.eye_inside += inside_bounds(b, eye);
    o.behind += glm::dot(glm::vec3(v.pos) - eye, forward) < scene.camera.near;
  }
  return o;
}

void expect_situation_and_equality(const Scene& scene, const FrameSettings& s, const std::string& what) {
  SCOPED_TRACE(what);
  Situation o = situation(scene, s);
  EXPECT_GT(o.eye_inside, 0u) << "no volume contains the eye";
  EXPECT_GT(o.behind, 0u) << "no VPL behind the camera";
  EXPECT_LT(o.eye_inside, o.vpls) << "every volume contains the eye: the outside case is untested";
  expect_same_as_unculled(scene, s, what);
}

TEST(Splatting, CameraInsideAndVolumesBehind) {
  // Inside the Cornell box, half way in, looking at the back wall: the lit floor and walls
  // nearer than the camera carry VPLs behind it, and the bigger volumes enclose the eye. The far
  // plane just behind the back wall cuts the volumes there: the splat must ignore it.
  Scene box = load_scene("cornell-box");
  box.camera.origin = {0.1f, -0.2f, 0.1f};
  box.camera.target = {0, 0, -1};
  box.camera.near = 0.05f;
  box.camera.far = 1.6f;
  for (int n : {1, 8})
    for (float delta_scale : {1.0f, 30.0f}) {
      FrameSettings s = small_frame(box, 94, 62, 32, n);
      s.delta *= delta_scale;
      expect_situation_and_equality(box, s, fmt::format("box N={} delta x{}", n, delta_scale));
    }

  // The ring seen from just above the floor between the light and the ring: glossy spheroids
  // and diffuse spheres around and behind the eye; a small delta makes the volumes huge.
  Scene ring = load_scene("glossy-ring");
  ring.camera.origin = {0.1f, 0.15f, 0.9f};
  ring.camera.target = {0, 0.05f, 0};
  FrameSettings s = small_frame(ring, 94, 62, 32, 8);
  s.delta *= 0.05f;
  expect_situation_and_equality(ring, s, "ring small delta");
}

}  // namespace
