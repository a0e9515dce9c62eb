// The spheroid of a glossy VPL lies inside the sphere of radius r around it (its far vertex is at
// a (1 + e) = r from the focus q), and the ellipsoid (the spheroid narrowed out of the plane of
// incidence) inside the spheroid, so every culling backend tests no more glossy VPLs with the
// spheroid than with spheres, and the floor (the VPLs whose volume holds the pixel's point) is no
// higher with the ellipsoid than with the spheroid, and lower on a frame lit off the normal: on
// roughness-plane (every VPL glossy) at every alpha of the README's sphere-vs-ellipsoid table (0.4,
// 0.2, 0.1, 0.05), on the GPU, averaged over the pixels (the figure the table reports), and with
// the same image (each reproduces the unculled estimate). The backends' own tests (tiles, froxels,
// proxies) are not monotone in the volume, so the ellipsoid's counts are printed, not ordered.
#include "gpu.h"

#include <fmt/core.h>

using namespace slc;
using namespace slc::test;

TEST(Ellipsoid, TestsNoMoreGlossyVplsThanSphere) {
  Scene scene = load_scene("roughness-plane");
  for (float alpha : {0.4f, 0.2f, 0.1f, 0.05f}) {
    Scene s_alpha = scene;
    for (Material& m : s_alpha.materials)
      if (std::max(m.f0.x, std::max(m.f0.y, m.f0.z)) > 0) m.alpha = alpha;
    for (const char* backend : {"tiled", "clustered", "splatting"}) {
      SCOPED_TRACE(fmt::format("alpha {} {}", alpha, backend));
      FrameSettings s = small_frame(s_alpha, 64, 40, 32, 4);
      Rendered ellipsoid = render_checked(s_alpha, s, backend);
      s.bounds = SLC_BOUNDS_SPHEROID;
      Rendered spheroid = render_checked(s_alpha, s, backend);
      s.bounds = SLC_BOUNDS_SPHERE;
      Rendered sphere = render_checked(s_alpha, s, backend);
      EXPECT_GT(ellipsoid.stats.glossy.vpls_per_pixel, 0);
      EXPECT_LE(spheroid.stats.glossy.vpls_per_pixel, sphere.stats.glossy.vpls_per_pixel);
      EXPECT_LT(ellipsoid.stats.glossy.floor_vpls_per_pixel, spheroid.stats.glossy.floor_vpls_per_pixel);
      EXPECT_LT(relative_rmse(ellipsoid.indirect, sphere.indirect), 1e-5);
      EXPECT_LT(relative_rmse(spheroid.indirect, sphere.indirect), 1e-5);
      std::printf("[ alpha %-4g %-9s ] glossy VPLs/px: ellipsoid %.2f, spheroid %.2f, sphere %.2f; floor %.3f, %.3f\n",
                  alpha, backend, ellipsoid.stats.glossy.vpls_per_pixel, spheroid.stats.glossy.vpls_per_pixel,
                  sphere.stats.glossy.vpls_per_pixel, ellipsoid.stats.glossy.floor_vpls_per_pixel,
                  spheroid.stats.glossy.floor_vpls_per_pixel);
    }
  }
}
