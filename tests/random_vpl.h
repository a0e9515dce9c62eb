// A random VPL, and its contribution at a point with the receiver facing it, for the CPU tests of
// harness/core/slc_math.h (test_bounds, test_estimator).
#pragma once
#include "rng.h"

namespace slc::test {

// A VPL with a random unit normal and wi at cos_i from it (the VPL's cos_i field is dot(n, wi) in
// float), random flux of magnitude about FLUX_MAG and random F0.
inline VplT<float> make_vpl(Rng& r, int kind, glm::dvec3 pos, double alpha, double cos_i, double flux_mag) {
  VplT<float> v;
  glm::dvec3 n = r.unit();
  glm::dvec3 wi = around(n, cos_i, 2 * kPi * r.u());
  v.pos = glm::vec3(pos), v.normal = glm::vec3(n), v.wi = glm::vec3(wi);
  v.cos_i = float(cos_i);
  v.flux = glm::vec3(flux_mag * glm::dvec3(r.range(0.2, 1), r.range(0.2, 1), r.range(0.2, 1)));
  v.f0 = glm::vec3(r.u(), r.u(), r.u());
  v.alpha = float(alpha);
  v.kind = kind;
  return v;
}

template <class T>
Contribution<T> contrib_at(const VplT<T>& v, glm::vec<3, T> p, T dmin) {
  // Receiver facing the VPL; only d2 and ibar matter for the acceptance test.
  glm::vec<3, T> w = p - v.pos;
  T l = glm::length(w);
  glm::vec<3, T> nz = l > T(0) ? -w / l : -v.normal;
  return vpl_contribution(v, p, nz, nz, glm::vec<3, T>(0.5), glm::vec<3, T>(0.04), T(0.5), dmin);
}

}  // namespace slc::test
