#version 460
#extension GL_GOOGLE_include_directive : require
// Per-VPL culling volume and xi, once per frame, before any backend culls.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 2) readonly buffer Counts { uint counts[]; };
layout(binding = 3) writeonly buffer Bounds { VplBounds bounds[]; };

void main() {
  uint j = gl_GlobalInvocationID.x;
  if (j >= counts[0]) return;
  bool fixed_range = (frame.vpl.z & SLC_FLAG_FIXED_RANGE) != 0;
  float xi = fixed_range ? 1.0 : vpl_xi(frame.vpl.y, j);
  bounds[j] = vpl_bounds(unpack_vpl(vpls[j]), xi, frame.culling.x, frame.culling.z,
                         (frame.vpl.z & SLC_FLAG_SPHERE_BOUNDS) != 0);
}
