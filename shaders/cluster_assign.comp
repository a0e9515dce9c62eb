#version 460
#extension GL_GOOGLE_include_directive : require
// One thread per (VPL, tile of its subset): walks the tile's clusters from the nearest to the
// farthest slice the proxy reached and pushes the VPL onto each cluster's list. A tile with back
// faces but no front face (camera inside the volume, or the near plane cutting it) starts at
// slice 0. A node past the buffer's capacity is counted, not written, and marks its cluster, whose
// pixels then fall back to the whole subset: an overflow costs time, never a light.
#include "cluster_common.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Counts { uint counts[]; };
layout(binding = 2) readonly buffer Ranges { uvec2 ranges[]; };
layout(binding = 3) buffer Heads { uint heads[]; };
layout(binding = 4) writeonly buffer Nodes { uvec2 nodes[]; };  // (VPL index, next node)
layout(binding = 5) writeonly buffer Overflowed { uint overflowed[]; };  // per cluster
layout(binding = 6) buffer Info { uint info[]; };  // [0] nodes requested
layout(push_constant) uniform Push { ClusterPush pc; };

void main() {
  uint j = gl_GlobalInvocationID.x, t = gl_GlobalInvocationID.y;
  if (j >= counts[0]) return;
  uvec2 r = ranges[j * (pc.grid.x * pc.grid.y) + t];
  if (r.y == CLUSTER_NONE) return;  // no back face: the proxy misses the tile
  uint far_slice = pc.grid.z - 1u - r.y;
  uint near_slice = r.x == CLUSTER_NONE ? 0u : min(r.x, far_slice);
  // The subset of VPL j: the last one that starts at or before j (subsets are contiguous).
  uint lo = 0u, hi = frame.screen.z * frame.screen.z;
  while (hi - lo > 1u) {
    uint mid = (lo + hi) / 2u;
    if (counts[SLC_COUNT_SUBSETS + mid] <= j) lo = mid;
    else hi = mid;
  }
  uvec2 tile = uvec2(t % pc.grid.x, t / pc.grid.x);
  for (uint k = near_slice; k <= far_slice; ++k) {
    uint c = cluster_index(lo, tile, k, pc.grid);
    uint node = atomicAdd(info[0], 1u);
    if (node < pc.lists.x) {
      nodes[node] = uvec2(j, atomicExchange(heads[c], node));
    } else {
      overflowed[c] = 1u;
    }
  }
}
