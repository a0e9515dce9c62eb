// Shared by the GPU tests: one device for the whole test binary, with the Khronos validation
// layer on; every render through here fails the test if the layer reported anything.
#pragma once
#include "reference_cache.h"
#include "run.h"
#include "scene.h"

#include <cmath>
#include <gtest/gtest.h>

namespace slc::test {

inline Device& device() {
  static Device d = create_device(getenv("SLC_DEVICE") ? getenv("SLC_DEVICE") : "", true);
  return d;
}

// Whatever a test did with the device, the validation layer must have stayed silent: checked
// once more when the test binary ends (CTest runs each test in a process of its own).
struct ValidationSilence : ::testing::Environment {
  void TearDown() override {
    if (getenv("SLC_VALIDATION") && device().validation_messages) {
      EXPECT_EQ(*device().validation_messages, 0u) << "validation layer messages during the test";
    }
  }
};
inline ::testing::Environment* const validation_silence = ::testing::AddGlobalTestEnvironment(new ValidationSilence);

// The references of the test binary, in memory (each test runs in a process of its own).
inline ReferenceCache& references() {
  static ReferenceCache cache;
  return cache;
}
// OPTIONS resolved and run: one record per backend.
inline std::vector<nlohmann::json> run_options(const RunOptions& options) {
  return run_all(device(), resolve(options), references());
}

// A small frame of a built-in scene: WIDTH x HEIGHT, RSM x RSM texels, interleave N.
inline FrameSettings small_frame(const Scene& scene, int width, int height, int rsm, int n) {
  FrameSettings s = scene.defaults;
  s.width = width, s.height = height, s.rsm = rsm, s.interleave = n;
  return s;
}

inline Rendered render_checked(const Scene& scene, const FrameSettings& s, const std::string& backend,
                               const BackendOptions& options = {}, const Effects* effects = nullptr) {
  Device& d = device();
  uint32_t before = *d.validation_messages;
  Rendered r = render(d, scene, frame_config(s, effects ? *effects : scene_effects(scene), options), backend);
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages while rendering with " << backend;
  return r;
}

// sqrt(sum (a - b)^2 / sum b^2) over RGB.
inline double relative_rmse(const std::vector<float>& a, const std::vector<float>& b) {
  double num = 0, den = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (i % 4 == 3) continue;
    double d = double(a[i]) - double(b[i]);
    num += d * d, den += double(b[i]) * double(b[i]);
  }
  return den > 0 ? std::sqrt(num / den) : std::sqrt(num);
}

inline bool all_finite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace slc::test
