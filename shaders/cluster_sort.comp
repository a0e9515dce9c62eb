#version 460
#extension GL_GOOGLE_include_directive : require
// One thread per cluster: sorts its list by VPL index (bottom-up merge sort of a linked list,
// O(L log L), no extra memory). The atomics of the assignment leave the lists in an arbitrary
// order; sorted, a pixel sums its VPLs in the order of the unculled loop, so the image is the same
// run after run (and the same as the unculled one wherever the unculled sum adds only zeros).
// Also gathers the list statistics of report().
#include "cluster_common.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

layout(binding = 0) buffer Heads { uint heads[]; };
layout(binding = 1) buffer Nodes { uvec2 nodes[]; };
layout(binding = 2) buffer Info { uint info[]; };  // [1] clusters touched, [2] longest list
layout(push_constant) uniform Push { ClusterPush pc; };

void main() {
  uint c = gl_GlobalInvocationID.x;
  if (c >= pc.lists.z) return;
  uint list = heads[c];
  if (list == CLUSTER_NONE) return;
  uint length = 0u;
  for (uint p = list; p != CLUSTER_NONE; p = nodes[p].y) ++length;
  atomicAdd(info[1], 1u);
  atomicMax(info[2], length);
  for (uint run = 1u; run < length; run *= 2u) {
    uint p = list, tail = CLUSTER_NONE;
    list = CLUSTER_NONE;
    while (p != CLUSTER_NONE) {
      // Merge the run at p with the run after it.
      uint q = p, p_size = 0u;
      while (p_size < run && q != CLUSTER_NONE) { ++p_size; q = nodes[q].y; }
      uint q_size = run;
      while (p_size > 0u || (q_size > 0u && q != CLUSTER_NONE)) {
        uint e;
        if (p_size == 0u || (q_size > 0u && q != CLUSTER_NONE && nodes[q].x < nodes[p].x)) {
          e = q; q = nodes[q].y; --q_size;
        } else {
          e = p; p = nodes[p].y; --p_size;
        }
        if (tail == CLUSTER_NONE) list = e; else nodes[tail].y = e;
        tail = e;
      }
      p = q;
    }
    nodes[tail].y = CLUSTER_NONE;
  }
  heads[c] = list;
}
