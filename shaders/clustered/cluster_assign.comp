#version 460
#extension GL_GOOGLE_include_directive : require
// One thread per (tile column of clusters, word of the batch's masks): turns the raster's marks
// into cluster membership, 32 VPLs at a time. A VPL belongs to the clusters from its nearest start
// mark to its farthest end mark; with no start mark (camera inside the volume, or the near plane
// cutting it) from slice 0; with a start beyond the last end (float error), to the last end's
// slice alone; with no end mark (no back face: the proxy misses the tile) to none. The starts
// buffer receives the membership masks; the ends buffer keeps the suffix ORs of the end marks.
#include "cluster_common.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

layout(binding = 0) buffer Starts { uint starts[]; };
layout(binding = 1) buffer Ends { uint ends[]; };
layout(binding = 2) buffer Info { uint info[]; };  // [0] list entries, summed over batches
layout(push_constant) uniform Push { ClusterPush pc; };

void main() {
  uint words = pc.batch.z, slices = pc.grid.z;
  uint column = gl_GlobalInvocationID.x / words, w = gl_GlobalInvocationID.x % words;
  if (column >= pc.grid.x * pc.grid.y * pc.batch.w) return;
  uint base = column * slices * words + w;
  uint any_start = 0u;
  for (uint k = 0u; k < slices; ++k) any_start |= starts[base + k * words];
  // ends[k] := the VPLs with an end mark at slice k or beyond.
  uint beyond = 0u;
  for (uint k = slices; k-- > 0u;) {
    beyond |= ends[base + k * words];
    ends[base + k * words] = beyond;
  }
  uint started = ~any_start, entries = 0u;
  for (uint k = 0u; k < slices; ++k) {
    uint i = base + k * words;
    uint until = ends[i], last = until & ~(k + 1u < slices ? ends[i + words] : 0u);
    started |= starts[i];
    uint member = (until & started) | last;
    starts[i] = member;
    entries += uint(bitCount(member));
  }
  if (entries > 0u) atomicAdd(info[0], entries);
}
