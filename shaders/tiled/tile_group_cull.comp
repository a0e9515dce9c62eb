#version 460
#extension GL_GOOGLE_include_directive : require
// Two-level tiled culling, the first level (--tile-groups): one workgroup per GROUP x GROUP tiles
// of a sub-image culls the sub-image's VPL subset against the group's sub-frustum, over the depth
// range of all its pixels (no Half-Z split), with the tile tests but the slab's (a slab needs a
// normal that fits every pixel). It writes the VPLs it keeps, in ascending order, to the group's
// list; tile_cull.comp then culls each tile against its group's list, not the whole subset. Every
// tile's sub-frustum lies in its group's and each test is conservative, so a VPL that may be
// accepted at one of the group's pixels stays on the list; the tiles walk it in ascending order,
// so every pixel still sums its VPLs in vpl_sum.comp's order.
#include "tile_cull.glsl"
layout(local_size_x_id = 0) in;  // a multiple of 32
layout(constant_id = 1) const uint TILE = 8;
layout(constant_id = 2) const uint GROUP = 4;    // tiles per side of a group
layout(constant_id = 3) const uint CAPACITY = 0;  // list entries per group: the largest subset
layout(constant_id = 4) const uint TESTS = SLC_TILE_TEST_AABB;
layout(constant_id = 5) const uint STATS = 0;
const uint THREADS = gl_WorkGroupSize.x;
const uint SIDE = TILE * GROUP;                              // sub-image pixels
const uint PIXELS = (SIDE * SIDE + THREADS - 1) / THREADS;  // per thread
const uint WORDS = THREADS / 32;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 3) readonly buffer Counts { uint counts[]; };
layout(binding = 4) readonly buffer Spheres { vec4 spheres[]; };
layout(binding = 5) writeonly buffer GroupLists { uint group_lists[]; };  // CAPACITY entries a group
layout(binding = 6) writeonly buffer GroupCounts { uint group_counts[]; };
layout(binding = 7) buffer Work { uint work[]; };  // stats frames: candidate tests, covered pixels

shared uint depth_min, depth_max;
shared uint hits[WORDS];       // this round's kept candidates, a bit per thread
shared uint before[WORDS + 1];  // kept candidates of this round in the words before each; [WORDS]: all

const uint FLOAT_INF_BITS = 0x7f800000u;

void main() {
  uint n = frame.screen.z, tid = gl_LocalInvocationIndex;
  uvec2 sub_size = frame.shading.zw;
  uvec2 per_sub = (sub_size + SIDE - 1) / SIDE;  // groups per sub-image: they never straddle two
  uvec2 g = gl_WorkGroupID.xy, sub = g / per_sub, origin = (g % per_sub) * SIDE;
  uint id = g.y * per_sub.x * n + g.x;
  if (tid == 0) depth_min = FLOAT_INF_BITS, depth_max = 0u;
  barrier();
  for (uint i = 0; i < PIXELS; ++i) {
    uint k = tid + i * THREADS;
    uvec2 p = origin + uvec2(k % SIDE, k / SIDE), sp = sub * sub_size + p;
    if (k >= SIDE * SIDE || p.x >= sub_size.x || p.y >= sub_size.y) continue;
    float depth = samples[sp.y * frame.shading.x + sp.x].pos_depth.w;
    if (depth > 0.0) atomicMin(depth_min, floatBitsToUint(depth)), atomicMax(depth_max, floatBitsToUint(depth));
  }
  barrier();
  float z_min = uintBitsToFloat(depth_min), z_max = uintBitsToFloat(depth_max);
  if (!(z_max > 0.0)) {  // no geometry: its tiles neither cull nor shade
    if (tid == 0) group_counts[id] = 0u;
    return;
  }
  uvec2 last = min(origin + SIDE, sub_size) - 1;
  TileCulling culling = TileCulling(tile_frustum(tile_slopes(origin * n + sub, last * n + sub + 1, frame.screen.xy,
                                                             frame.proj.xy)),
                                    tile_depth_range(z_min, z_max), vec2(0.0), false, 0u, 0u, 0.0, 0.0, vec3(0.0),
                                    vec2(0.0), vec2(0.0));
  uint subset = SLC_COUNT_SUBSETS + sub.x + n * sub.y;
  uint first = counts[subset], size = counts[subset + 1] - first, kept = 0;
  if (STATS == 1 && tid == 0) atomicAdd(work[0], size);
  // A round of THREADS candidates: each thread tests one, and those kept take consecutive entries in
  // candidate order (their rank among the round's kept ones, after the rounds before).
  for (uint round = 0; round < size; round += THREADS) {
    if (tid < WORDS) hits[tid] = 0u;
    barrier();
    uint c = round + tid, j = first + c;
    bool hit = c < size && candidate_test(spheres[j], bounds[j], culling, TESTS, 0u).x;
    if (hit) atomicOr(hits[tid / 32], 1u << (tid % 32));
    barrier();
    if (tid == 0) {
      uint sum = 0;
      for (uint w = 0; w < WORDS; ++w) before[w] = sum, sum += bitCount(hits[w]);
      before[WORDS] = sum;
    }
    barrier();
    if (hit)
      group_lists[id * CAPACITY + kept + before[tid / 32] + bitCount(hits[tid / 32] & ((1u << (tid % 32)) - 1u))] = j;
    kept += before[WORDS];
    barrier();  // read before the next round clears them
  }
  if (tid == 0) group_counts[id] = kept;
}
