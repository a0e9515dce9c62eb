#version 460
#extension GL_GOOGLE_include_directive : require
// Indexed indirect draw arguments of the splatting pass: subset k draws one proxy instance per VPL
// of the subset (counts[SLC_COUNT_SUBSETS + k] on), so no instance is spent on an empty slot.
#include "config.h"
layout(local_size_x = SLC_GROUP_1D) in;
layout(constant_id = 0) const uint SUBSETS = 1;        // N^2
layout(constant_id = 1) const uint PROXY_INDICES = 3;  // of the proxy mesh's triangles

layout(binding = 0) readonly buffer Counts { uint counts[]; };
layout(binding = 1) writeonly buffer Args { uint args[]; };  // VkDrawIndexedIndirectCommand (5 uints) per subset

void main() {
  uint k = gl_GlobalInvocationID.x;
  if (k >= SUBSETS) return;
  uint instances = counts[SLC_COUNT_SUBSETS + k + 1] - counts[SLC_COUNT_SUBSETS + k];
  args[5 * k] = PROXY_INDICES;
  args[5 * k + 1] = instances;
  args[5 * k + 2] = 0u;  // first index
  args[5 * k + 3] = 0u;  // vertex offset
  args[5 * k + 4] = 0u;  // first instance
}
