// Hand-made culling volumes, laid out as vpl_bounds lays them out, for the backends' tests.
#pragma once
#include "slc_math.h"

namespace slc::test {

inline gpu::VplBounds sphere_volume(glm::vec3 centre, float r) {
  gpu::VplBounds b{};
  b.sphere = glm::vec4(centre, r);
  b.shape = glm::vec4(r, r, r, 0);
  return b;
}

// A prolate spheroid: semi-axis A along the unit AXIS, B across it.
inline gpu::VplBounds spheroid_volume(glm::vec3 centre, glm::vec3 axis, float a, float b) {
  glm::vec3 t1, t2;
  orthonormal_basis(axis, t1, t2);
  glm::vec3 r0 = axis / a, r1 = t1 / b, r2 = t2 / b;
  gpu::VplBounds o{};
  o.sphere = glm::vec4(centre, a);
  o.axis = glm::vec4(axis, 1);
  o.shape = glm::vec4(a, b, b, 0);
  o.m0 = glm::vec4(r0, -glm::dot(r0, centre));
  o.m1 = glm::vec4(r1, -glm::dot(r1, centre));
  o.m2 = glm::vec4(r2, -glm::dot(r2, centre));
  return o;
}

}  // namespace slc::test
