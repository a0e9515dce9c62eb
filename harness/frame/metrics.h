// Error of an image against a reference, over the pixels with geometry (RGBA, A = coverage).
#pragma once
#include "backend.h"

#include <cstddef>
#include <cstdint>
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

// Temporal stability over the frames of a static scene, each with its own seed: the flicker of
// the indirect image (RMS change from the previous frame over the RMS of the frame, covered pixels;
// NaN for the first frame and for a black one), and the RMSE of the running mean against
// REFERENCE (if given): how fast the mean of frames converges to the exact image.
class TemporalStats {
 public:
  explicit TemporalStats(const std::vector<float>* reference) : reference(reference) {}
  void add(const float* image, size_t floats);  // RGBA, A = coverage
  std::vector<double> flicker, running_mean_rmse;

 private:
  const std::vector<float>* reference;
  std::vector<float> previous, mean;
  std::vector<double> sum;
};

// VPLs per covered pixel of one stats frame. Tested: VPLs whose exact contribution a backend
// evaluated at the pixel after all of its culling; FP (false positives): tested and rejected by
// the exact test. The same definition for every backend, per lobe and for both lobes together.
// Floor: VPLs whose bounding volume holds the pixel's point (vpl_floor.comp), what culling with
// these volumes cannot go below; the same for every backend of a configuration.
struct LobeStats {
  double vpls_per_pixel = 0, fp_vpls_per_pixel = 0, floor_vpls_per_pixel = 0;
};
struct VplStats {
  size_t covered_pixels = 0;
  LobeStats all, diffuse, glossy;
};
// Per-pixel count images (screen layout): R tested, G false positives, B accepted, A 1.
struct CountImages {
  std::vector<float> all, diffuse, glossy;
};
// STATS: the stats buffer (uvec4 per shading pixel, backend.h); FLOOR: the floor counts (uvec2 per
// shading pixel: diffuse, glossy); INDIRECT: the screen-layout indirect image, whose A marks the
// covered pixels. IMAGES: also the count images.
VplStats count_vpls(const uint32_t* stats, const uint32_t* floor, const float* indirect, int width, int height,
                    const FrameLayout& layout, CountImages* images = nullptr);

}  // namespace slc
