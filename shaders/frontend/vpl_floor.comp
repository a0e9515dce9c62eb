#version 460
#extension GL_GOOGLE_include_directive : require
// The floor of culling with these bounding volumes, in stats frames only: per shading pixel and
// lobe, the VPLs of its subset whose volume holds the pixel's point. A backend that culls with
// the volumes (any tile, cluster or proxy) tests at least these at the pixel, and the exact test
// accepts at most these (the volumes are conservative), so tested / floor is a backend's culling
// slack and floor / accepted the volumes' own. Counts only: untimed work, no shading.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 3) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 4) readonly buffer Counts { uint counts[]; };
layout(binding = 5) writeonly buffer Floor { uvec2 floor_counts[]; };  // diffuse, glossy

void main() {
  uvec2 sp = gl_GlobalInvocationID.xy;
  if (sp.x >= frame.shading.x || sp.y >= frame.shading.y) return;
  uint index = sp.y * frame.shading.x + sp.x;
  vec4 p = samples[index].pos_depth;
  uvec2 inside = uvec2(0u);
  if (p.w > 0.0) {
    uint subset = SLC_COUNT_SUBSETS + subset_of(sp, frame.shading, frame.screen.z);
    for (uint j = counts[subset], end = counts[subset + 1]; j < end; ++j)
      if (inside_bounds(bounds[j], p.xyz)) inside += vpls[j].pos.w == SLC_KIND_GLOSSY ? uvec2(0u, 1u) : uvec2(1u, 0u);
  }
  floor_counts[index] = inside;
}
