#version 460
#extension GL_GOOGLE_include_directive : require
// One group: the per-group VPL counts of vpl_compact.comp (COUNT) become exclusive offsets, in
// group order; the totals go to counts[0..2] and to the end of the subset table.
#include "common.glsl"
layout(local_size_x = SLC_COMPACT_THREADS) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) buffer Counts { uint counts[]; };
layout(binding = 2) buffer Groups { uint groups[]; };

shared uint sums[SLC_COMPACT_THREADS];

void main() {
  uint tid = gl_LocalInvocationID.x;
  uint total = (frame.vpl.x + SLC_COMPACT_THREADS - 1u) / SLC_COMPACT_THREADS;
  uint chunk = (total + SLC_COMPACT_THREADS - 1u) / SLC_COMPACT_THREADS;
  uint begin = min(tid * chunk, total), end = min(begin + chunk, total);
  uint mine = 0u;
  for (uint g = begin; g < end; ++g) mine += groups[g];
  sums[tid] = mine;
  barrier();
  if (tid == 0u) {
    uint sum = 0u;
    for (uint t = 0u; t < SLC_COMPACT_THREADS; ++t) { uint c = sums[t]; sums[t] = sum; sum += c; }
    counts[0] = sum;
    counts[1] = sum - counts[2];
    counts[SLC_COUNT_SUBSETS + frame.screen.z * frame.screen.z] = sum;
  }
  barrier();
  uint offset = sums[tid];
  for (uint g = begin; g < end; ++g) { uint c = groups[g]; groups[g] = offset; offset += c; }
}
