// Same seed, same device: bit-identical images and counts, run after run, for every backend;
// different seeds: different xi, and different images from the stochastic backends.
#include "gpu.h"
#include "slc_math.h"

#include <cstring>

using namespace slc;
using namespace slc::test;

static bool bit_identical(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

class EveryBackend : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryBackend, SameSeedGivesBitIdenticalFrames) {
  Scene scene = load_scene("glossy-ring");
  FrameSettings s = small_frame(scene, 64, 40, 24, 4);
  s.seed = 7;
  BackendOptions options;
  options["cluster_tile"] = 8;
  Rendered a = render_checked(scene, s, GetParam(), options), b = render_checked(scene, s, GetParam(), options);
  EXPECT_TRUE(bit_identical(a.indirect, b.indirect));
  EXPECT_TRUE(bit_identical(a.final_image, b.final_image));
  EXPECT_TRUE(bit_identical(a.counts.diffuse, b.counts.diffuse));
  EXPECT_TRUE(bit_identical(a.counts.glossy, b.counts.glossy));
  EXPECT_EQ(a.vpls.vpls, b.vpls.vpls);
  EXPECT_EQ(a.stats.all.vpls_per_pixel, b.stats.all.vpls_per_pixel);
  EXPECT_EQ(a.stats.all.fp_vpls_per_pixel, b.stats.all.fp_vpls_per_pixel);

  if (GetParam() == "reference") return;  // the exact sum does not depend on xi
  s.seed = 8;
  Rendered c = render_checked(scene, s, GetParam(), options);
  EXPECT_FALSE(bit_identical(a.indirect, c.indirect)) << "another seed must give other xi and another estimate";
}

INSTANTIATE_TEST_SUITE_P(Determinism, EveryBackend, ::testing::ValuesIn(backend_names()),
                         [](const auto& info) { return info.param; });

TEST(Determinism, SeedsGiveDifferentXi) {
  int same = 0;
  for (uint32_t j = 0; j < 10000; ++j) same += vpl_xi(1, j) == vpl_xi(2, j);
  EXPECT_LT(same, 5);
}
