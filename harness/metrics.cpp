#include "metrics.h"
#include "error.h"

#include <algorithm>
#include <cmath>

namespace slc {

ImageError image_error(const std::vector<float>& test, const std::vector<float>& reference) {
  if (test.size() != reference.size()) throw Error("internal: images of different sizes compared");
  ImageError e;
  double se = 0, rel = 0, sum_t = 0, sum_r = 0;
  for (size_t i = 0; i + 3 < test.size(); i += 4) {
    if (!(reference[i + 3] > 0)) continue;
    ++e.pixels;
    for (int c = 0; c < 3; ++c) {
      double t = test[i + c], r = reference[i + c], d = t - r;
      se += d * d;
      rel += d * d / (r * r + kRelMseEpsilon);
      sum_t += t, sum_r += r;
      e.max_abs = std::max(e.max_abs, std::abs(d));
    }
  }
  double n = double(e.pixels) * 3;
  if (n > 0) {
    e.rmse = std::sqrt(se / n);
    e.rel_mse = rel / n;
    e.mean_rel_bias = sum_r > 0 ? (sum_t - sum_r) / sum_r : 0;
  }
  return e;
}

std::vector<float> error_image(const std::vector<float>& test, const std::vector<float>& reference) {
  std::vector<float> out(reference.size());
  for (size_t i = 0; i + 3 < out.size(); i += 4) {
    for (int c = 0; c < 3; ++c) out[i + c] = std::abs(test[i + c] - reference[i + c]);
    out[i + 3] = reference[i + 3];
  }
  return out;
}

} // namespace slc
