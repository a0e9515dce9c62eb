#version 460
#extension GL_GOOGLE_include_directive : require
// One fragment per (pixel, VPL) whose view ray leaves the VPL's proxy mesh through a back face:
// the exact acceptance test of vpl_sum.comp and its estimate c~(z) N^2, added by the blender.
// Blending follows primitive order, so each pixel sums its VPLs in increasing j, like vpl_sum.comp.
#include "common.glsl"
layout(constant_id = 0) const uint STATS = 0;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Materials { Material materials[]; };
layout(binding = 3) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 5) buffer Stats { uint stats[]; };  // per shading pixel and lobe: VPLs tested, accepted (common.glsl)

layout(location = 0) flat in uint vpl;
layout(location = 0) out vec4 out_color;

// Relative view-depth slack of the behind-the-proxy rejection (float depth, interpolated 1/w).
const float DEPTH_SLACK = 1e-4;

void main() {
  // The viewport places the sub-image at its place in the shading layout.
  uvec2 sp = uvec2(gl_FragCoord.xy);
  uint index = sp.y * frame.shading.x + sp.x;
  GSample g = samples[index];
  // No geometry, or the surface lies behind the exit point of the convex proxy on this ray: the
  // point is outside the proxy, hence outside the volume, and the exact test would reject it.
  if (!(g.pos_depth.w > 0.0) || g.pos_depth.w > (1.0 + DEPTH_SLACK) / gl_FragCoord.w) discard;
  Surface s = make_surface(g, materials[uint(g.normal_mat.w)], frame.eye.xyz);
  Contribution c = surface_contribution(s, vpls[vpl], frame.culling.y);
  bool fixed_range = (frame.vpl.z & SLC_FLAG_FIXED_RANGE) != 0;
  bool accepted;
  vec3 estimate = rr_estimate(c, xi_of(vpls[vpl]), frame.culling.x, fixed_range, accepted);
  if (STATS == 1) {
    uint lobe = vpls[vpl].pos.w == SLC_KIND_GLOSSY ? 2u : 0u;
    atomicAdd(stats[4 * index + lobe], 1u);
    if (accepted) atomicAdd(stats[4 * index + lobe + 1], 1u);
  }
  if (!accepted) discard;
  uint n = frame.screen.z;
  out_color = vec4(estimate * float(n * n), 0.0);
}
