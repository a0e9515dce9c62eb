// Random draws for the CPU-side tests, with the distributions written out (std:: distributions
// differ between standard libraries, so a seed gives the same trials everywhere).
#pragma once
#include "slc_math.h"

#include <cstdint>
#include <initializer_list>
#include <random>

namespace slc::test {

// std::mt19937_64: the volume tests (test_bounds, test_estimator) and the tile tests (tiles.h).
struct Rng {
  std::mt19937_64 g;
  explicit Rng(uint64_t seed) : g(seed) {}
  double u() { return double(g() >> 11) * 0x1.0p-53; }          // [0, 1)
  double u01() { return double((g() >> 11) + 1) * 0x1.0p-53; }  // (0, 1]
  double range(double lo, double hi) { return lo + (hi - lo) * u(); }
  double log_range(double lo, double hi) { return lo * std::pow(hi / lo, u()); }
  glm::dvec3 unit() {  // uniform on the unit sphere
    double z = 2 * u() - 1, phi = 2 * kPi * u(), s = std::sqrt(std::max(0.0, 1 - z * z));
    return {s * std::cos(phi), s * std::sin(phi), z};
  }
  glm::dvec3 ball() { return unit() * std::cbrt(u()); }  // uniform in the unit ball
};

// splitmix64, with pick: the GLSL mirror tests' inputs (test_glsl_mirror, test_beckmann_gpu) and
// the Beckmann lobes' trials.
struct SplitMix {
  uint64_t s;
  explicit SplitMix(uint64_t seed) : s(seed) {}
  uint64_t next() {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull, z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double u() { return double(next() >> 11) * 0x1.0p-53; }
  double log_range(double lo, double hi) { return lo * std::pow(hi / lo, u()); }
  glm::dvec3 unit() {
    double z = 2 * u() - 1, phi = 2 * kPi * u(), r = std::sqrt(std::max(0.0, 1 - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
  }
  template <class T>
  T pick(std::initializer_list<T> l) {
    return l.begin()[next() % l.size()];
  }
};

// Unit vector at cosine C from unit Z, azimuth PHI.
inline glm::dvec3 around(glm::dvec3 z, double c, double phi) {
  glm::dvec3 x, y;
  orthonormal_basis(z, x, y);
  double s = std::sqrt(std::max(0.0, 1 - c * c));
  return glm::normalize(s * std::cos(phi) * x + s * std::sin(phi) * y + c * z);
}
// The same at a random azimuth.
inline glm::dvec3 around(glm::dvec3 z, double c, SplitMix& r) { return around(z, c, 2 * kPi * r.u()); }

}  // namespace slc::test
