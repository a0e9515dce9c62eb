// Error of an image against a reference, over the pixels with geometry (RGBA, A = coverage).
#pragma once
#include <cstddef>
#include <vector>

namespace slc {

struct ImageError {
  double rmse = 0;           // sqrt(mean (t - r)^2) over pixels and channels
  double rel_mse = 0;        // mean (t - r)^2 / (r^2 + kRelMseEpsilon)
  double mean_rel_bias = 0;  // (sum t - sum r) / sum r: signed
  double max_abs = 0;        // max |t - r|
  size_t pixels = 0;
};
constexpr double kRelMseEpsilon = 1e-2;

ImageError image_error(const std::vector<float>& test, const std::vector<float>& reference);
// |t - r| per channel, A copied from the reference.
std::vector<float> error_image(const std::vector<float>& test, const std::vector<float>& reference);

} // namespace slc
