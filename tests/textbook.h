// The textbook Beckmann and Blinn-Phong terms [Walter07 eqs. 25, 27 with the exact erf Lambda],
// in double, written out here independently of slc_math.h (test_beckmann, test_beckmann_gpu).
#pragma once
#include "config.h"
#include "slc_math.h"

#include <algorithm>
#include <cmath>

namespace slc::test {

inline double textbook_d(double cos_h, double alpha) {
  if (cos_h <= 0) return 0;
  double c2 = cos_h * cos_h, tan2 = (1 - c2) / c2;
  return std::exp(-tan2 / (alpha * alpha)) / (kPi * alpha * alpha * c2 * c2);
}
inline double textbook_blinn_phong_d(double cos_h, double alpha) {
  if (cos_h <= 0) return 0;
  double n = 2 / (alpha * alpha) - 2;
  return (n + 2) / (2 * kPi) * std::pow(cos_h, n);
}
inline double textbook_ndf_d(int ndf, double cos_h, double alpha) {
  return ndf == SLC_NDF_BLINN_PHONG ? textbook_blinn_phong_d(cos_h, alpha) : textbook_d(cos_h, alpha);
}
inline double textbook_lambda(double cos_w, double alpha) {
  double sin_w = std::sqrt(std::max(0.0, 1 - cos_w * cos_w));
  if (sin_w == 0) return 0;
  double c = cos_w / (alpha * sin_w);
  return (std::erf(c) - 1) / 2 + std::exp(-c * c) / (2 * c * std::sqrt(kPi));
}

}  // namespace slc::test
