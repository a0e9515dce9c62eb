// The spheroid of a glossy VPL lies inside the sphere of radius r around it (its far vertex is at
// a (1 + e) = r from the focus q), so with ellipsoid bounds every culling backend tests no more
// glossy VPLs than with spheres: on roughness-plane (every VPL glossy) at every alpha of the
// README's sphere-vs-ellipsoid table (0.4, 0.2, 0.1, 0.05), on the GPU, averaged over the pixels (the
// figure the table reports), and with the same image (both reproduce the unculled estimate).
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
      s.sphere_bounds = true;
      Rendered sphere = render_checked(s_alpha, s, backend);
      EXPECT_GT(ellipsoid.stats.glossy.vpls_per_pixel, 0);
      EXPECT_LE(ellipsoid.stats.glossy.vpls_per_pixel, sphere.stats.glossy.vpls_per_pixel);
      EXPECT_LT(relative_rmse(ellipsoid.indirect, sphere.indirect), 1e-5);
      std::printf("[ alpha %-4g %-9s ] glossy VPLs/px: ellipsoid %.2f, sphere %.2f\n", alpha, backend,
                  ellipsoid.stats.glossy.vpls_per_pixel, sphere.stats.glossy.vpls_per_pixel);
    }
  }
}
