#include "metrics.h"
#include "error.h"

#include <algorithm>
#include <cmath>

namespace slc {

VplStats count_vpls(const uint32_t* stats, const uint32_t* floor, const float* indirect, int width, int height,
                    const FrameLayout& l, CountImages* images) {
  size_t pixels = size_t(width) * height;
  if (images) {
    for (auto* image : {&images->all, &images->diffuse, &images->glossy}) image->assign(pixels * 4, 0.0f);
  }
  uint64_t tested[2] = {}, accepted[2] = {}, inside[2] = {};
  VplStats out;
  uint32_t n = l.interleave;
  for (uint32_t y = 0; y < uint32_t(height); ++y)
    for (uint32_t x = 0; x < uint32_t(width); ++x) {
      size_t p = size_t(y) * width + x;
      if (!(indirect[p * 4 + 3] > 0)) continue;
      size_t s = size_t((y % n) * l.sub_height + y / n) * l.shading_width + (x % n) * l.sub_width + x / n;
      const uint32_t* c = stats + 4 * s;  // diffuse tested, accepted, glossy tested, accepted
      for (int lobe = 0; lobe < 2; ++lobe)
        tested[lobe] += c[2 * lobe], accepted[lobe] += c[2 * lobe + 1], inside[lobe] += floor[2 * s + lobe];
      if (images) {
        auto put = [&](std::vector<float>& image, uint32_t t, uint32_t a) {
          float* q = image.data() + p * 4;
          q[0] = float(t), q[1] = float(t - a), q[2] = float(a), q[3] = 1;
        };
        put(images->diffuse, c[0], c[1]);
        put(images->glossy, c[2], c[3]);
        put(images->all, c[0] + c[2], c[1] + c[3]);
      }
      ++out.covered_pixels;
    }
  if (out.covered_pixels) {
    double covered = double(out.covered_pixels);
    auto lobe = [&](uint64_t t, uint64_t a, uint64_t f) {
      return LobeStats{double(t) / covered, double(t - a) / covered, double(f) / covered};
    };
    out.diffuse = lobe(tested[0], accepted[0], inside[0]);
    out.glossy = lobe(tested[1], accepted[1], inside[1]);
    out.all = lobe(tested[0] + tested[1], accepted[0] + accepted[1], inside[0] + inside[1]);
  }
  return out;
}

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

void TemporalStats::add(const float* image, size_t n) {
  if (previous.empty()) {
    flicker.push_back(NAN);
  } else {
    double diff = 0, norm = 0;
    for (size_t i = 0; i < n; ++i) {
      if (i % 4 == 3 || !(image[i - i % 4 + 3] > 0)) continue;
      double d = double(image[i]) - previous[i];
      diff += d * d, norm += double(image[i]) * image[i];
    }
    flicker.push_back(norm > 0 ? std::sqrt(diff / norm) : NAN);
  }
  previous.assign(image, image + n);
  if (!reference) return;
  sum.resize(n, 0.0), mean.resize(n);
  double k = double(flicker.size());
  for (size_t i = 0; i < n; ++i) sum[i] += image[i], mean[i] = float(sum[i] / k);
  running_mean_rmse.push_back(image_error(mean, *reference).rmse);
}

}  // namespace slc
