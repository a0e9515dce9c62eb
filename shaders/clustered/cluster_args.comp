#version 460
#extension GL_GOOGLE_include_directive : require
// Indirect draw arguments of the cluster raster: batch b of subset s draws one proxy instance per
// VPL of ranks b B .. b B + B - 1 that the subset holds, so no instance is spent on an empty slot.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

layout(binding = 0) readonly buffer Counts { uint counts[]; };  // subset firsts from SLC_COUNT_SUBSETS
layout(binding = 1) writeonly buffer Args { uvec4 args[]; };  // VkDrawIndirectCommand per (batch, subset)
layout(push_constant) uniform Push { uint subsets, batches, batch_size, vertices; } pc;  // vertices per proxy

void main() {
  uint k = gl_GlobalInvocationID.x;
  if (k >= pc.subsets * pc.batches) return;
  uint s = k % pc.subsets, first = (k / pc.subsets) * pc.batch_size;
  uint size = counts[SLC_COUNT_SUBSETS + s + 1] - counts[SLC_COUNT_SUBSETS + s];
  args[k] = uvec4(pc.vertices, size > first ? min(size - first, pc.batch_size) : 0u, 0u, 0u);
}
