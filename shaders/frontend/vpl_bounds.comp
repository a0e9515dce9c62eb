#version 460
#extension GL_GOOGLE_include_directive : require
// Per-VPL culling volume and xi, once per frame, before any backend culls; xi also goes with the
// VPL (flux.w), and the tiled backend's per-frame records: the view-space sphere, and a
// ellipsoid's test space.
#include "vpl_records.glsl"  // the culling tests' per-VPL records: view sphere, test space, planes
layout(local_size_x = SLC_GROUP_1D) in;
// 0: the run has no glossy VPLs; every VPL takes the diffuse path and the ellipsoid code folds away.
layout(constant_id = 0) const uint GLOSSY_ON = 1;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) buffer Vpls { Vpl vpls[]; };
layout(binding = 2) readonly buffer Counts { uint counts[]; };
layout(binding = 3) writeonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 4) writeonly buffer Spheres { vec4 spheres[]; };

void main() {
  uint j = gl_GlobalInvocationID.x;
  if (j >= counts[0]) return;
  bool fixed_range = (frame.vpl.z & SLC_FLAG_FIXED_RANGE) != 0;
  float xi = fixed_range ? 1.0 : vpl_xi(frame.vpl.y, j);
  VplData v = unpack_vpl(vpls[j]);
  if (GLOSSY_ON == 0) v.kind = SLC_KIND_DIFFUSE;
  VplBounds b = vpl_bounds(v, xi, frame.culling.x, frame.culling.z, (frame.vpl.z >> SLC_FLAG_BOUNDS_SHIFT) & 3u);
  if (b.axis.w > 0.0) b = with_test_space(b, frame.view, frame.eye.xyz);
  b = with_view_planes(b, frame.view, v.pos, v.normal);
  bounds[j] = b;
  spheres[j] = view_sphere(b, frame.view);
  vpls[j].flux.w = xi;
}
