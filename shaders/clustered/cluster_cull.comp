#version 460
#extension GL_GOOGLE_include_directive : require
// Volumes assigned to froxels in a compute pass (--cluster-assign compute), as many engines do:
// no rasterizer. One group per (sub-image tile, subset) column of clusters; its threads take the
// batch's VPLs of the subset and test each volume against every froxel of the column that its
// depth extent reaches, with the tiled backend's tests (tile_cull.glsl): the sphere against the
// froxel's sub-frustum, then an ellipsoid's planes and unit-space AABB tests and the VPL's tangent
// plane. A hit sets the VPL's bit in the froxel's membership mask, which cluster_shade.comp walks
// as it walks the raster path's.
#include "cluster_common.glsl"
#include "../tiled/tile_cull.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 2) readonly buffer Counts { uint counts[]; };
layout(binding = 3) readonly buffer Spheres { vec4 spheres[]; };  // view_sphere() per VPL
layout(binding = 4) buffer Members { uint members[]; };           // per cluster: B / 32 words
layout(binding = 5) buffer Info { uint info[]; };                 // [0] list entries, summed over batches
layout(push_constant) uniform Push { ClusterPush pc; };

const uint TESTS = SLC_TILE_TEST_AABB | SLC_TILE_TEST_PLANES | SLC_TILE_TEST_TANGENT;

// View depths of slice K's pixels, widened by the margin: depth_slice puts a depth in slice K only
// between these (the first slice also takes every depth before the near plane, the last every one
// beyond the far plane, which no pixel has but by float error).
vec2 slice_depths(uint k, uint slices) {
  float near = frame.proj.z, ratio = frame.proj.w / frame.proj.z;
  float lo = k == 0u ? 0.0 : near * pow(ratio, float(k) / float(slices));
  float hi = k + 1u == slices ? frame.proj.w : near * pow(ratio, float(k + 1u) / float(slices));
  return vec2(lo * (1.0 - CLUSTER_DEPTH_MARGIN), hi * (1.0 + CLUSTER_DEPTH_MARGIN));
}

void main() {
  uint n = frame.screen.z, slices = pc.grid.z, subset = gl_WorkGroupID.z + pc.draw.x;
  uvec2 tile = gl_WorkGroupID.xy, sub = uvec2(subset % n, subset / n), sub_size = frame.shading.zw;
  // The tile's screen rectangle: sub-image pixel u is screen pixel u N + sub.
  uvec2 origin = tile * pc.grid.w, last = min(origin + pc.grid.w, sub_size) - 1u;
  TileFrustum frustum = tile_frustum(tile_slopes(origin * n + sub, last * n + sub + 1u, frame.screen.xy, frame.proj.xy));
  uint first = counts[SLC_COUNT_SUBSETS + subset] + pc.batch.x;  // the VPL of the batch's bit 0
  uint end = counts[SLC_COUNT_SUBSETS + subset + 1u];
  uint size = end > first ? min(end - first, pc.batch.y) : 0u;  // 0: the subset has no VPL in this batch
  uint entries = 0u;
  for (uint r = gl_LocalInvocationIndex; r < size; r += gl_WorkGroupSize.x) {
    vec4 s = spheres[first + r];
    if (s.w == 0.0) continue;  // reaches nothing
    VplBounds b = bounds[first + r];
    // The slices its depth extent reaches: depth_slice is monotone.
    float d = -s.z, hz = s.w < 0.0 ? ellipsoid_depth_reach(b.view_axis, b.view_minor) : abs(s.w);
    float reach = (1.0 + TILE_MARGIN) * hz + TILE_MARGIN * abs(d);
    uint k0 = depth_slice((d - reach) * (1.0 - CLUSTER_DEPTH_MARGIN), frame.proj, slices);
    float far_end = (d + reach) * (1.0 + CLUSTER_DEPTH_MARGIN);
    uint k1 = isnan(far_end) ? slices - 1u : depth_slice(far_end, frame.proj, slices);
    for (uint k = k0; k <= k1; ++k) {
      TileCulling froxel = TileCulling(frustum, slice_depths(k, slices), vec2(0.0), false, 0u, 0u, 0.0, 0.0,
                                       vec3(0.0), vec2(0.0), vec2(0.0));
      if (!candidate_test(s, b, froxel, TESTS, 0u).x) continue;
      atomicOr(members[cluster_index(subset, tile, k, pc.grid) * pc.batch.z + r / 32u], 1u << (r % 32u));
      ++entries;
    }
  }
  if (entries > 0u) atomicAdd(info[0], entries);
}
