#version 460
#extension GL_GOOGLE_include_directive : require
// Packs the VPL candidates in slot order, so VPL indices, and with them xi_j, do not depend on
// thread timing: one thread per slot, a group scans its SLC_COMPACT_THREADS slots in shared
// memory. COUNT (SCATTER = 0) writes each group's count of VPLs for vpl_compact_scan.comp, which
// turns them into offsets; SCATTER = 1 writes the VPLs there and the first VPL of each subset
// (slots are subset-major, vpl_generate.comp).
#include "common.glsl"
layout(local_size_x = SLC_COMPACT_THREADS) in;
layout(constant_id = 0) const uint SCATTER = 0;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Candidates { Vpl candidates[]; };
layout(binding = 2) writeonly buffer Vpls { Vpl vpls[]; };
layout(binding = 3) buffer Counts { uint counts[]; };
layout(binding = 4) buffer Groups { uint groups[]; };  // per group: its VPL count, then its first VPL

shared uint scan[SLC_COMPACT_THREADS];
shared uint glossy;

bool valid(Vpl v) { return max3(v.flux.rgb) > 0.0; }

void main() {
  uint slot = gl_GlobalInvocationID.x, tid = gl_LocalInvocationID.x, slots = frame.vpl.x;
  Vpl v;
  bool made = false;
  if (slot < slots) v = candidates[slot], made = valid(v);
  if (tid == 0u) glossy = 0u;
  scan[tid] = uint(made);
  barrier();
  for (uint step = 1u; step < SLC_COMPACT_THREADS; step *= 2u) {  // inclusive scan (Hillis-Steele)
    uint add = tid >= step ? scan[tid - step] : 0u;
    barrier();
    scan[tid] += add;
    barrier();
  }
  if (SCATTER == 0u) {
    if (made && v.pos.w == SLC_KIND_GLOSSY) atomicAdd(glossy, 1u);
    barrier();
    if (tid == SLC_COMPACT_THREADS - 1u) {
      groups[gl_WorkGroupID.x] = scan[tid];
      atomicAdd(counts[2], glossy);
    }
    return;
  }
  uint index = groups[gl_WorkGroupID.x] + scan[tid] - uint(made);
  if (made) vpls[index] = v;
  uint per_subset = slots / (frame.screen.z * frame.screen.z);
  if (slot < slots && slot % per_subset == 0u) counts[SLC_COUNT_SUBSETS + slot / per_subset] = index;
}
