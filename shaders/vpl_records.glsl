// The per-VPL records of the culling tests: what depends on a VPL and the camera only, computed
// once per VPL and frame (the front end's vpl_bounds.comp stores them in VplBounds) so that a
// backend's test of a tile or cluster costs the least: the view-space bounding sphere, the
// ellipsoid's test space (eye and camera axes after the stretch to the unit sphere) and its
// view-space plane records. Mirrors harness/core/vpl_records.h formula for formula.
#ifndef SLC_VPL_RECORDS_GLSL
#define SLC_VPL_RECORDS_GLSL
#include "common.glsl"

// Row I of the view rotation is world-space camera axis I (x right, y up, z backwards).
vec3 view_axis(mat4 view, int i) { return vec3(view[0][i], view[1][i], view[2][i]); }

// The per-VPL hot record: the bounding sphere in view space, radius negated for an ellipsoid
// (whose own test follows a hit), 0 if the VPL reaches nothing.
vec4 view_sphere(VplBounds b, mat4 view) {
  vec3 c = (view * vec4(b.sphere.xyz, 1.0)).xyz;
  return vec4(c, b.axis.w > 0.0 ? -b.sphere.w : b.sphere.w);
}

// The far-plane rotation Q of an ellipsoid's test space (applied as v * Q), taking the stretched
// far plane's normal to z. The stretch is p' = M (p - centre) with M = diag(1/a, 1/b, 1/c) R^T,
// so a normal n maps to M^-T n = diag(a, b, c) R^T n = (a^2 m0.n, b^2 m1.n, c^2 m2.n). Every
// tile's far plane has the normal FORWARD, so Q depends on the VPL and the camera only. Any
// rotation keeps the test conservative (the unit sphere is invariant), so a degenerate normal
// falls back to Q = I.
mat3 far_plane_rotation(VplBounds b, vec3 forward) {
  vec3 n = vec3(b.shape.x * b.shape.x * dot(b.m0.xyz, forward), b.shape.y * b.shape.y * dot(b.m1.xyz, forward),
                b.shape.z * b.shape.z * dot(b.m2.xyz, forward));
  float len = length(n);
  if (!(len > 0.0) || isinf(len)) return mat3(1.0);
  n /= len;
  vec3 t, s;
  orthonormal_basis(n, t, s);
  return mat3(t, s, n);
}

// The eye and camera axes in test space p'' = T (p - centre), T = Q^T M (one matrix for the
// stretch and the rotation): the sub-frustum's edges there are eye'' + depth (s x'' + t y'' - z'').
struct TestSpace {
  vec3 eye, x, y, z;
};

TestSpace test_space(VplBounds b, mat4 view, vec3 eye, mat3 q) {
  mat3 t = transpose(q) * transpose(mat3(b.m0.xyz, b.m1.xyz, b.m2.xyz));  // rows m0, m1, m2, then Q^T
  TestSpace o;
  o.eye = t * (eye - b.sphere.xyz);
  o.x = t * view_axis(view, 0);
  o.y = t * view_axis(view, 1);
  o.z = t * view_axis(view, 2);
  return o;
}

// B with its test space for the camera (VIEW, EYE), as vpl_bounds.comp stores it.
VplBounds with_test_space(VplBounds b, mat4 view, vec3 eye) {
  TestSpace s = test_space(b, view, eye, far_plane_rotation(b, -view_axis(view, 2)));
  b.test_eye = vec4(s.eye, 0.0), b.test_x = vec4(s.x, 0.0), b.test_y = vec4(s.y, 0.0), b.test_z = vec4(s.z, 0.0);
  return b;
}

TestSpace stored_test_space(VplBounds b) {
  TestSpace s;
  s.eye = b.test_eye.xyz, s.x = b.test_x.xyz, s.y = b.test_y.xyz, s.z = b.test_z.xyz;
  return s;
}

// B with its view-space plane records for the camera VIEW, as vpl_bounds.comp stores them, from
// the VPL's position POS and normal NORMAL: the axes that give an ellipsoid's support, E E^T =
// c^2 I + (a^2 - c^2) e0 e0^T + (b^2 - c^2) e1 e1^T for E = R diag(a, b, c), and the tangent plane
// (a lobe never emits below its surface: I(w) has the factor max(n.w, 0)).
VplBounds with_view_planes(VplBounds b, mat4 view, vec3 pos, vec3 normal) {
  mat3 r = mat3(view);
  float a2 = b.shape.x * b.shape.x, b2 = b.shape.y * b.shape.y, c2 = b.shape.z * b.shape.z;
  bool ellipsoid = b.axis.w > 0.0;
  float k0 = ellipsoid ? sqrt(max(a2 - c2, 0.0)) : 0.0, k1 = ellipsoid ? sqrt(max(b2 - c2, 0.0)) : 0.0;
  b.view_axis = vec4(r * b.axis.xyz * k0, c2);
  b.view_minor = vec4(ellipsoid ? r * normalize(b.m1.xyz) * k1 : vec3(0.0), 0.0);
  vec3 n = r * normal, q = (view * vec4(pos, 1.0)).xyz;
  b.view_plane = vec4(n, -dot(n, q));
  return b;
}

#endif
