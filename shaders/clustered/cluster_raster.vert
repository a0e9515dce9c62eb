#version 460
#extension GL_GOOGLE_include_directive : require
// One instance per VPL of the draw's batch of its subset: the proxy polytope (it circumscribes the unit sphere)
// mapped onto the VPL's sphere or ellipsoid. Every vertex computes its whole triangle, so the
// triangle's view-space plane, depth range and facing reach the fragment shader as flat values
// with or without a geometry shader.
#include "cluster_common.glsl"
#ifdef CLUSTER_PULL
// Vertex pulling (no geometry shader, no extension): 6 vertices per triangle, two triangles of
// the dilated polygon (cluster_dilate.glsl); each vertex dilates the whole triangle and emits its
// corner, and the fragment shader cuts to the grown bounding box as for the emulation.
#include "cluster_dilate.glsl"
const uint CORNERS = 6u;
#else
const uint CORNERS = 3u;
#endif

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 2) readonly buffer Counts { uint counts[]; };
// pc.draw.y triangles: 3 vertices each, then one unit-space plane (n, d) per triangle, d >= 1.
layout(binding = 3) readonly buffer Mesh { vec4 mesh[]; };
layout(push_constant) uniform Push { ClusterPush pc; };

layout(location = 0) flat out vec4 v_plane;  // view space: n.p = d on the triangle (|n| ~ 1), outside n.p > d
layout(location = 1) flat out vec4 v_info;   // x, y min and max view depth of the triangle, z 1 front-facing, w 1 valid
layout(location = 2) flat out uint v_vpl;    // rank in the batch: the VPL's bit in the cluster masks
layout(location = 3) flat out vec4 v_box;    // vertex pulling: the grown bounding box (else the geometry shader's)

// Clip space with the far plane at infinity: clip z >= 0 iff view depth >= near, never z > w.
// x and y are rescaled from the screen to the subset's viewport, its whole block of tiles: tile
// pixel t covers screen pixels [t N T, (t + 1) N T), and the last tile may reach past the screen.
vec4 to_clip(vec3 p) {
  float depth = -p.z;
  vec2 screen = vec2(p.x / frame.proj.x, -p.y / frame.proj.y);
  vec2 scale = vec2(frame.screen.xy) / (vec2(pc.grid.xy) * float(pc.grid.w * frame.screen.z));
  return vec4((screen + depth) * scale - depth, depth - frame.proj.z, depth);
}

void main() {
  uint j = counts[SLC_COUNT_SUBSETS + pc.draw.x] + pc.batch.x + uint(gl_InstanceIndex);
  uint tri = uint(gl_VertexIndex) / CORNERS, corner = uint(gl_VertexIndex) % CORNERS;
  v_vpl = uint(gl_InstanceIndex);
  v_box = vec4(0.0);
  v_plane = vec4(0.0);
  v_info = vec4(0.0);
  gl_Position = vec4(0.0, 0.0, 2.0, 1.0);  // beyond the far side of the clip volume: culled
  if (j >= counts[SLC_COUNT_SUBSETS + pc.draw.x + 1]) return;
  VplBounds b = bounds[j];
  if (!(b.sphere.w > 0.0)) return;  // reaches nothing

  // Unit space -> view space: p = c + E u with E = V R diag(a, b, c') (R = I, a = b = c' = r for a
  // sphere). Planes: n = E^-T n_u = V R diag(1/a, 1/b, 1/c') n_u, scaled by c' (the smallest semi-axis).
  mat3 v3 = mat3(frame.view);
  vec3 c = (frame.view * vec4(b.sphere.xyz, 1.0)).xyz;
  vec3 e0, e1, e2;
  float sa, sb, sc;
  if (b.axis.w > 0.0) {
    e0 = v3 * b.axis.xyz; e1 = v3 * normalize(b.m1.xyz); e2 = v3 * normalize(b.m2.xyz);
    sa = b.shape.x; sb = b.shape.y; sc = b.shape.z;
  } else {
    e0 = v3[0]; e1 = v3[1]; e2 = v3[2];
    sa = b.sphere.w; sb = b.sphere.w; sc = b.sphere.w;
  }
  vec3 p[3];
  for (uint i = 0u; i < 3u; ++i) {
    vec3 u = mesh[3u * tri + i].xyz;
    p[i] = c + (e0 * (sa * u.x) + e1 * (sb * u.y) + e2 * (sc * u.z));
  }
  vec4 pu = mesh[3u * pc.draw.y + tri];
  vec3 np = e0 * (pu.x * sc / sa) + e1 * (pu.y * sc / sb) + e2 * pu.z;
  float d = pu.w * sc + dot(np, c);
  // The eye (the origin) sees the outer side iff 0 > d.
  v_plane = vec4(np, d);
  v_info = vec4(min(-p[0].z, min(-p[1].z, -p[2].z)), max(-p[0].z, max(-p[1].z, -p[2].z)), d < 0.0 ? 1.0 : 0.0, 1.0);
#ifdef CLUSTER_PULL
  vec2 strip[4];
  int count = dilated_polygon(vec4[3](to_clip(p[0]), to_clip(p[1]), to_clip(p[2])), pc.viewport, strip, v_box);
  uint k = corner < 3u ? corner : corner - 2u;  // triangles (0, 1, 2) and (1, 2, 3) of the strip
  if (k < uint(count) && (corner < 3u || count == 4)) gl_Position = window_to_clip(strip[k], pc.viewport);
#else
  gl_Position = to_clip(p[corner]);
#endif
}
