// The same small frame on two independent Vulkan drivers: Mesa's lavapipe and Google's
// SwiftShader (chromium's, found by CMake, tests/drivers.cmake). Two compilers, subgroup sizes 8
// and 4, push descriptors on one and ordinary descriptor sets on the other. Where SwiftShader is
// missing the test says so and still renders and checks the lavapipe half.
#include "gpu.h"

#include <cstdlib>
#include <tuple>

using namespace slc;

namespace {

// What differs between the drivers is the rasterizer: lavapipe snaps vertices to 8 sub-pixel bits,
// SwiftShader to 4, so pixels on silhouettes (of the G-buffer and of the RSM) are covered by
// different surfaces. Measured at this frame (cornell-box 64x48, RSM 16, N 2): the same VPLs
// generated, VPLs/pixel within 0.01 %, the direct image differs at 2.1 % of the pixels (by more
// than 1 %), the indirect image by a relative RMSE of 0.9 % (edge texels of the RSM make slightly
// different VPLs). Glossy-ring, whose ring is mostly silhouette at this size, differs by 0.35 % in
// VPLs/pixel; roughness-plane by 0.06 %.
constexpr double kCountTolerance = 1e-3;     // relative, VPLs/pixel of each lobe and the floor
constexpr double kSilhouettePixels = 0.05;   // share of direct-image pixels that may differ by > 1 %
constexpr double kIndirectTolerance = 2e-2;  // relative RMSE of the indirect image

struct Half {
  std::string driver;
  std::map<std::string, Rendered> backends;
};

// A backend by its label: its name, or its name and one option ("clustered cluster_assign=compute").
Rendered render_label(Device& d, const Scene& scene, const FrameSettings& s, const std::string& label) {
  size_t space = label.find(' '), eq = label.find('=');
  BackendOptions options = BackendOptions::object();
  if (space != std::string::npos) options[label.substr(space + 1, eq - space - 1)] = label.substr(eq + 1);
  return render(d, scene, frame_config(s, scene_effects(scene), options), label.substr(0, space));
}

Half render_on(const std::string& selector, const Scene& scene, const FrameSettings& s,
               const std::vector<std::string>& backends) {
  Device d = create_device(selector, true);
  Half half{d.info.name + " (" + d.info.driver + ")", {}};
  for (const std::string& b : backends) {
    half.backends[b] = render_label(d, scene, s, b);
    EXPECT_EQ(*d.validation_messages, 0u) << half.driver << ": validation layer messages with " << b;
  }
  destroy_device(d);
  return half;
}

// Share of pixels whose RGB differs by more than 1 % (of the larger of the two).
double differing_pixels(const std::vector<float>& a, const std::vector<float>& b) {
  size_t differ = 0;
  for (size_t i = 0; i < a.size(); i += 4) {
    double d = 0, m = 0;
    for (size_t c = 0; c < 3; ++c) {
      d += std::abs(double(a[i + c]) - double(b[i + c]));
      m += std::max(std::abs(double(a[i + c])), std::abs(double(b[i + c])));
    }
    differ += d > 1e-2 * m;
  }
  return double(differ) / double(a.size() / 4);
}

bool sees_swiftshader() {
  for (const DeviceInfo& i : list_devices())
    if (i.name.find("SwiftShader") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(Drivers, SameFrameOnLavapipeAndSwiftShader) {
#ifdef SLC_SWIFTSHADER_ICD
  // Beside the system's drivers (lavapipe), not instead of them.
  setenv("VK_ADD_DRIVER_FILES", SLC_SWIFTSHADER_ICD, 1);
#endif
  // Clustered: the geometry-shader emulation on lavapipe, vertex pulling on SwiftShader; and its
  // compute assignment on both.
  const std::vector<std::string> backends = {"unculled", "tiled", "splatting", "clustered",
                                             "clustered cluster_assign=compute"};
  Scene scene = load_scene("cornell-box");
  FrameSettings s = test::small_frame(scene, 64, 48, 16, 2);
  Half lavapipe = render_on("llvmpipe", scene, s, backends);
  for (auto& [name, r] : lavapipe.backends) {
    EXPECT_TRUE(test::all_finite(r.final_image)) << name;
    EXPECT_GT(r.stats.all.vpls_per_pixel, 0) << name;
  }
  if (!sees_swiftshader()) GTEST_SKIP() << "only one driver (lavapipe): SwiftShader not found; lavapipe half passed";
  Half swiftshader = render_on("SwiftShader", scene, s, backends);
  const VplCounts &lg = lavapipe.backends["unculled"].vpls, &wg = swiftshader.backends["unculled"].vpls;
  printf("  %s\n  %s\n  VPLs generated: %u and %u (diffuse %u, %u; glossy %u, %u)\n", lavapipe.driver.c_str(),
         swiftshader.driver.c_str(), lg.vpls, wg.vpls, lg.diffuse, wg.diffuse, lg.glossy, wg.glossy);
  EXPECT_EQ(wg.vpls, lg.vpls);
  EXPECT_EQ(wg.diffuse, lg.diffuse);
  EXPECT_EQ(wg.glossy, lg.glossy);
  for (const std::string& b : backends) {
    const Rendered &l = lavapipe.backends[b], &w = swiftshader.backends[b];
    double silhouettes = differing_pixels(w.direct, l.direct), indirect = test::relative_rmse(w.indirect, l.indirect);
    printf("  %-32s VPLs/pixel %9.4f and %9.4f; direct: %.2f %% of pixels differ; indirect: rel. RMSE %.2e\n",
           b.c_str(), l.stats.all.vpls_per_pixel, w.stats.all.vpls_per_pixel, 100 * silhouettes, indirect);
    for (auto [lobe, lv, wv] : {std::tuple{"both lobes", l.stats.all.vpls_per_pixel, w.stats.all.vpls_per_pixel},
                                {"diffuse", l.stats.diffuse.vpls_per_pixel, w.stats.diffuse.vpls_per_pixel},
                                {"glossy", l.stats.glossy.vpls_per_pixel, w.stats.glossy.vpls_per_pixel},
                                {"floor", l.stats.all.floor_vpls_per_pixel, w.stats.all.floor_vpls_per_pixel}})
      EXPECT_NEAR(wv, lv, kCountTolerance * lv) << b << ", " << lobe << ": VPLs/pixel differ by more than 0.1 %";
    EXPECT_LT(silhouettes, kSilhouettePixels) << b << ": direct images differ beyond the silhouettes";
    EXPECT_LT(indirect, kIndirectTolerance) << b << ": indirect images differ";
  }
}
