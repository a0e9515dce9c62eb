#version 460
#extension GL_GOOGLE_include_directive : require
// Packs the VPL candidates in slot order (one group: a chunk per thread, a scan of the
// chunk counts), so VPL indices, and with them xi_j, do not depend on thread timing.
#include "common.glsl"
layout(local_size_x = SLC_COMPACT_THREADS) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Candidates { Vpl candidates[]; };
layout(binding = 2) writeonly buffer Vpls { Vpl vpls[]; };
layout(binding = 3) buffer Counts { uint counts[]; };  // [0] VPLs, [1] diffuse, [2] glossy

shared uint offsets[SLC_COMPACT_THREADS];

bool valid(Vpl v) { return max3(v.flux.rgb) > 0.0; }

void main() {
  uint slots = frame.vpl.x;
  uint chunk = (slots + SLC_COMPACT_THREADS - 1) / SLC_COMPACT_THREADS;
  uint begin = min(gl_LocalInvocationID.x * chunk, slots), end = min(begin + chunk, slots);
  uint mine = 0, glossy = 0;
  for (uint i = begin; i < end; ++i)
    if (valid(candidates[i])) { ++mine; glossy += uint(candidates[i].pos.w == SLC_KIND_GLOSSY); }
  offsets[gl_LocalInvocationID.x] = mine;
  barrier();
  if (gl_LocalInvocationID.x == 0) {
    uint sum = 0;
    for (uint t = 0; t < SLC_COMPACT_THREADS; ++t) { uint c = offsets[t]; offsets[t] = sum; sum += c; }
    counts[0] = sum;
  }
  barrier();
  uint out_index = offsets[gl_LocalInvocationID.x];
  for (uint i = begin; i < end; ++i)
    if (valid(candidates[i])) vpls[out_index++] = candidates[i];
  atomicAdd(counts[1], mine - glossy);
  atomicAdd(counts[2], glossy);
}
