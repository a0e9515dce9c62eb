// The per-VPL records of the culling tests, in C++: what depends on a VPL and the camera only,
// computed once per VPL and frame (the front end's vpl_bounds.comp stores them in VplBounds) so
// that a backend's test of a tile or cluster costs the least: the view-space bounding sphere, the
// ellipsoid's test space (eye and camera axes after the stretch to the unit sphere) and its
// view-space plane records. shaders/vpl_records.glsl mirrors it formula for formula.
#pragma once
#include "config.h"
#include "slc_math.h"

#include <algorithm>
#include <cmath>
#include <glm/glm.hpp>

namespace slc {

// Row I of the view rotation is world-space camera axis I (x right, y up, z backwards).
inline glm::vec3 view_axis(const glm::mat4& view, int i) { return {view[0][i], view[1][i], view[2][i]}; }

// The per-VPL hot record: the bounding sphere in view space, radius negated for an ellipsoid
// (whose own test follows a hit), 0 if the VPL reaches nothing.
inline glm::vec4 view_sphere(const gpu::VplBounds& b, const glm::mat4& view) {
  glm::vec3 c = glm::vec3(view * glm::vec4(glm::vec3(b.sphere), 1.0f));
  return glm::vec4(c, b.axis.w > 0.0f ? -b.sphere.w : b.sphere.w);
}

// The far-plane rotation Q of an ellipsoid's test space (applied as v * Q), taking the stretched
// far plane's normal to z. The stretch is p' = M (p - centre) with M = diag(1/a, 1/b, 1/c) R^T,
// so a normal n maps to M^-T n = diag(a, b, c) R^T n = (a^2 m0.n, b^2 m1.n, c^2 m2.n). Every
// tile's far plane has the normal FORWARD, so Q depends on the VPL and the camera only. Any
// rotation keeps the test conservative (the unit sphere is invariant), so a degenerate normal
// falls back to Q = I.
inline glm::mat3 far_plane_rotation(const gpu::VplBounds& b, glm::vec3 forward) {
  glm::vec3 n(b.shape.x * b.shape.x * glm::dot(glm::vec3(b.m0), forward),
              b.shape.y * b.shape.y * glm::dot(glm::vec3(b.m1), forward),
              b.shape.z * b.shape.z * glm::dot(glm::vec3(b.m2), forward));
  float len = glm::length(n);
  if (!(len > 0.0f) || std::isinf(len)) return glm::mat3(1.0f);
  n /= len;
  glm::vec3 t, s;
  orthonormal_basis(n, t, s);
  return glm::mat3(t, s, n);
}

// The eye and camera axes in test space p'' = T (p - centre), T = Q^T M (one matrix for the
// stretch and the rotation): the sub-frustum's edges there are eye'' + depth (s x'' + t y'' - z'').
struct TestSpace {
  glm::vec3 eye, x, y, z;
};

inline TestSpace test_space(const gpu::VplBounds& b, const glm::mat4& view, glm::vec3 eye, const glm::mat3& q) {
  glm::mat3 t = glm::transpose(q) * glm::transpose(glm::mat3(glm::vec3(b.m0), glm::vec3(b.m1), glm::vec3(b.m2)));
  TestSpace o;
  o.eye = t * (eye - glm::vec3(b.sphere));
  o.x = t * view_axis(view, 0);
  o.y = t * view_axis(view, 1);
  o.z = t * view_axis(view, 2);
  return o;
}

// B with its test space for the camera (VIEW, EYE), as vpl_bounds.comp stores it.
inline gpu::VplBounds with_test_space(gpu::VplBounds b, const glm::mat4& view, glm::vec3 eye) {
  TestSpace s = test_space(b, view, eye, far_plane_rotation(b, -view_axis(view, 2)));
  b.test_eye = glm::vec4(s.eye, 0), b.test_x = glm::vec4(s.x, 0), b.test_y = glm::vec4(s.y, 0);
  b.test_z = glm::vec4(s.z, 0);
  return b;
}

inline TestSpace stored_test_space(const gpu::VplBounds& b) {
  return {glm::vec3(b.test_eye), glm::vec3(b.test_x), glm::vec3(b.test_y), glm::vec3(b.test_z)};
}

// B with its view-space plane records for the camera VIEW, as vpl_bounds.comp stores them, from
// the VPL's position POS and normal NORMAL: the axes that give an ellipsoid's support, E E^T =
// c^2 I + (a^2 - c^2) e0 e0^T + (b^2 - c^2) e1 e1^T for E = R diag(a, b, c), and the tangent plane
// (a lobe never emits below its surface: I(w) has the factor max(n.w, 0)).
inline gpu::VplBounds with_view_planes(gpu::VplBounds b, const glm::mat4& view, glm::vec3 pos, glm::vec3 normal) {
  glm::mat3 r(view);
  float a2 = b.shape.x * b.shape.x, b2 = b.shape.y * b.shape.y, c2 = b.shape.z * b.shape.z;
  bool ellipsoid = b.axis.w > 0.0f;
  float k0 = ellipsoid ? std::sqrt(std::max(a2 - c2, 0.0f)) : 0.0f,
        k1 = ellipsoid ? std::sqrt(std::max(b2 - c2, 0.0f)) : 0.0f;
  b.view_axis = glm::vec4(r * glm::vec3(b.axis) * k0, c2);
  b.view_minor = glm::vec4(ellipsoid ? r * glm::normalize(glm::vec3(b.m1)) * k1 : glm::vec3(0.0f), 0.0f);
  glm::vec3 n = r * normal, q = glm::vec3(view * glm::vec4(pos, 1.0f));
  b.view_plane = glm::vec4(n, -glm::dot(n, q));
  return b;
}

}  // namespace slc
