// Shared by the GPU tests: one device for the whole test binary, with the Khronos validation
// layer on; every render through here fails the test if the layer reported anything.
#pragma once
#include "reference_cache.h"
#include "run.h"
#include "scene.h"

#include <cmath>
#include <cstring>
#include <gtest/gtest.h>
#include <vector>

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

// The front end's passes only (no backend): G-buffer, RSM, VPLs and their volumes, interleaving.
inline Frontend front_only(const Scene& scene, const FrameSettings& s) {
  Device& d = device();
  Frontend f = create_frontend(d, scene, s, scene_effects(scene));
  GpuTimer timer = create_timer(d, 64);
  VkCommandBuffer cmd = begin_commands(d);
  timer_reset(cmd, timer);
  record_front(cmd, f, timer);
  submit_and_wait(d);
  return f;
}

// A mirror kernel of shaders/tests (binding 0: IN, binding 1: one OUT per input; push constant:
// the count) over IN, read back; the validation layer must stay silent.
template <class Out, class In>
std::vector<Out> run_mirror(const char* shader, const std::vector<In>& in) {
  Device& d = device();
  uint32_t before = *d.validation_messages;
  std::vector<Out> out(in.size());
  {
    Pipeline pipe = create_compute_pipeline(d, shader, sizeof(uint32_t));
    Buffer inputs = create_buffer(d, "mirror.inputs", in.size() * sizeof(In), true);
    Buffer outputs = create_buffer(d, "mirror.outputs", in.size() * sizeof(Out), true);
    memcpy(inputs.data, in.data(), in.size() * sizeof(In));
    uint32_t count = uint32_t(in.size());
    VkCommandBuffer cmd = begin_commands(d);
    bind(d, cmd, pipe, {inputs, outputs}, &count);
    vkCmdDispatch(cmd, groups(count, SLC_GROUP_1D), 1, 1);
    VkMemoryBarrier2 barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
    barrier.srcStageMask = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, barrier.srcAccessMask = VK_ACCESS_2_SHADER_WRITE_BIT;
    barrier.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT, barrier.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
    VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
    dep.memoryBarrierCount = 1, dep.pMemoryBarriers = &barrier;
    vkCmdPipelineBarrier2(cmd, &dep);
    submit_and_wait(d);
    memcpy(out.data(), outputs.data, in.size() * sizeof(Out));
  }  // frees the pipeline and buffers before the validation count
  EXPECT_EQ(*d.validation_messages, before) << "validation layer messages around " << shader;
  return out;
}

// Least-squares slope of log(y) over log(x): a K-seed mean's RMSE falls like K^slope.
inline double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double n = double(x.size()), sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    double a = std::log(x[i]), b = std::log(y[i]);
    sx += a, sy += b, sxx += a * a, sxy += a * b;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace slc::test
