#version 460
#extension GL_GOOGLE_include_directive : require
// One fragment per (triangle, tile) that the triangle touches. A front face marks the VPL in the
// start mask of the cluster of its nearest slice, a back face in the end mask of its farthest;
// cluster_assign.comp turns the marks into the range between them.
// The depth bound is the triangle's plane over the whole tile: 1 / depth is linear in screen
// space, so over the tile it lies between its values at the corners, unless the plane turns
// edge-on inside the tile; either way the triangle's own depth range also bounds it.
#include "cluster_common.glsl"
layout(constant_id = 0) const uint EMULATED = 0;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 4) buffer Starts { uint starts[]; };  // per cluster: B / 32 words, bit per VPL of the batch
layout(binding = 5) buffer Ends { uint ends[]; };
layout(push_constant) uniform Push { ClusterPush pc; };
layout(location = 0) flat in vec4 f_plane;
layout(location = 1) flat in vec4 f_info;
layout(location = 2) flat in uint f_vpl;
layout(location = 3) flat in vec4 f_box;

// View depth at which the ray through screen point NDC meets the plane n.p = d.
float plane_depth(vec2 ndc) {
  vec3 ray = vec3(ndc.x * frame.proj.x, -ndc.y * frame.proj.y, -1.0);  // view depth 1
  return f_plane.w / dot(f_plane.xyz, ray);
}

void main() {
  if (EMULATED == 1u && (any(lessThan(gl_FragCoord.xy, f_box.xy)) || any(greaterThan(gl_FragCoord.xy, f_box.zw))))
    return;
  ivec2 tile = ivec2(floor(gl_FragCoord.xy - pc.viewport.xy));
  if (any(lessThan(tile, ivec2(0))) || any(greaterThanEqual(tile, ivec2(pc.grid.xy)))) return;
  // The tile's footprint on screen: N T screen pixels a side (it holds every pixel of the
  // sub-image tile, whichever subset).
  vec2 side = vec2(float(pc.grid.w * frame.screen.z));
  vec2 lo = vec2(tile) * side / vec2(frame.screen.xy) * 2.0 - 1.0;
  vec2 hi = vec2(tile + 1) * side / vec2(frame.screen.xy) * 2.0 - 1.0;
  float t0 = plane_depth(lo), t1 = plane_depth(vec2(hi.x, lo.y));
  float t2 = plane_depth(vec2(lo.x, hi.y)), t3 = plane_depth(hi);
  float tmin = min(min(t0, t1), min(t2, t3)), tmax = max(max(t0, t1), max(t2, t3));
  float zlo = f_info.x, zhi = f_info.y;
  if (tmin > 0.0 && tmax < 1e30) {  // plane in front of the eye over the whole tile (no NaN passes)
    zlo = clamp(tmin, f_info.x, f_info.y);
    zhi = clamp(tmax, f_info.x, f_info.y);
  }
  uint slices = pc.grid.z, bit = 1u << (f_vpl % 32u);
  if (f_info.z > 0.5) {
    uint k = depth_slice(zlo * (1.0 - CLUSTER_DEPTH_MARGIN), frame.proj, slices);
    atomicOr(starts[cluster_index(pc.draw.x, uvec2(tile), k, pc.grid) * pc.batch.z + f_vpl / 32u], bit);
  } else {
    uint k = isnan(zhi) ? slices - 1u : depth_slice(zhi * (1.0 + CLUSTER_DEPTH_MARGIN), frame.proj, slices);
    atomicOr(ends[cluster_index(pc.draw.x, uvec2(tile), k, pc.grid) * pc.batch.z + f_vpl / 32u], bit);
  }
}
