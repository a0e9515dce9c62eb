#version 460
#extension GL_GOOGLE_include_directive : require
// Compute tiled culling with bounding ellipsoids [Tokuyoshi17] on Modified Half-Z [Stewart15]:
// one group per TILE x TILE tile of a sub-image, which sees one VPL subset. The group finds the
// tile's depth bounds, splits them at halfZ into two sub-frustums, culls the subset's volumes
// into one shared-memory light list per sub-frustum, and every pixel shades its list with the
// exact Russian-roulette test of vpl_sum.comp. A list is a bit mask over a batch of BATCH
// candidates: it cannot overflow, so the subset is culled and shaded batch after batch and no
// VPL is ever dropped; atomicOr commutes and pixels walk the bits in ascending order, so the
// sum runs in vpl_sum.comp's order on every device, run after run.
//
// Built twice: SLC_LIST_BALLOT sets a list's bits with one subgroup ballot per subgroup instead of
// one atomic per hit. It needs subgroup ballot in compute and full subgroups, and a capability
// the device lacks may not even be declared, so it is a second module, not a specialization.
#ifdef SLC_LIST_BALLOT
#extension GL_KHR_shader_subgroup_ballot : require
#endif
#include "tile_cull.glsl"
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint TILE = 16;
layout(constant_id = 2) const uint BATCH = 2048;  // a multiple of 32
layout(constant_id = 3) const uint STATS = 0;
layout(constant_id = 4) const uint TESTS = SLC_TILE_TEST_AABB;  // SLC_TILE_TEST_* after the sphere's
layout(constant_id = 5) const uint BINS = 0;                    // depth bins per tile (2.5D culling), 0: none
// 1: a list entry reaches a pixel's exact test only if the pixel's point is inside its volume and
// in front of its VPL's surface (12 multiply-adds on 48 bytes of the bounds and 32 of the VPL, where
// the exact test reads 80 and evaluates two BRDFs): the floor of culling with these volumes.
layout(constant_id = 6) const uint PIXEL_TEST = 0;
// Two-level culling (tile_group_cull.comp): a tile culls its group of GROUP x GROUP tiles' list,
// CAPACITY entries a group, instead of its subset; 0: one level, the paper's.
layout(constant_id = 7) const uint GROUP = 0;
layout(constant_id = 8) const uint CAPACITY = 0;
// A group has fewer threads than pixels when TILE^2 exceeds the device's limit.
const uint THREADS = gl_WorkGroupSize.x;
const uint PIXELS = (TILE * TILE + THREADS - 1) / THREADS;  // per thread

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Materials { Material materials[]; };
layout(binding = 3) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 4) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 5) readonly buffer Counts { uint counts[]; };
layout(binding = 6) writeonly buffer Shading { vec4 shading[]; };
layout(binding = 7) writeonly buffer Stats { uvec4 stats[]; };  // per lobe: list entries tested, accepted
layout(binding = 8) readonly buffer Spheres { vec4 spheres[]; };  // view_sphere() per VPL
layout(binding = 9) readonly buffer GroupLists { uint group_lists[]; };
layout(binding = 10) readonly buffer GroupCounts { uint group_counts[]; };
// Stats frames: candidate tests, covered pixels and, with the pixel test, the list entries it tested.
layout(binding = 11) buffer Work { uint work[]; };
// The first row of groups of this dispatch: a long pass is split into bounded submits (tiled.cpp).
layout(push_constant) uniform Band { uint first_row; } band;

// Depths are positive, so their float bits order like the floats: uint atomics suffice.
shared uint depth_min, depth_max, depth_max2, depth_min2;
const uint WORDS = BATCH / 32;
shared uint list_a[WORDS];  // sub-frustum A: depths [min, max2], pixels at or before halfZ
shared uint list_b[WORDS];  // sub-frustum B: depths [min2, max], pixels beyond halfZ
// With the pixel test, each list's entries in ascending order (their bits' batch offsets) and count.
const uint ENTRIES = PIXEL_TEST == 1u ? BATCH : 1u;
shared uint entries_a[ENTRIES], entries_b[ENTRIES];
shared uint count_a, count_b;
shared uint bins_a, bins_b;  // depth bins holding pixels of A, of B
shared vec3 slab_n;          // the slab's normal: the tile's first pixel's, 0 if it has no geometry
shared uint slab_a_lo, slab_a_hi, slab_b_lo, slab_b_hi;  // n.p over A's, B's pixels, as ordered_bits
shared uint covered;                                     // stats frames: pixels with geometry


const uint FLOAT_INF_BITS = 0x7f800000u;
const uint NO_PIXEL = 0xffffffffu;  // a thread's pixel slot beyond the tile or the sub-image

// The VPL of the tile's candidate K: of its subset, whose VPLs start at LIST, or of its group's
// list, which starts at LIST; either way in ascending order.
uint candidate_vpl(uint list, uint k) { return GROUP > 0u ? group_lists[list + k] : list + k; }

// Does VPL J meet sub-frustum A, B?
bvec2 cull_candidate(TileCulling t, uint j) { return candidate_test(spheres[j], bounds[j], t, TESTS, BINS); }

#ifdef SLC_LIST_BALLOT
// A subgroup's lanes take consecutive candidates (full subgroups: the lanes of all subgroups are
// 0 .. THREADS - 1), so one lane ORs the subgroup's ballot into the word(s) it covers.
uint candidate_lane() { return gl_SubgroupID * gl_SubgroupSize + gl_SubgroupInvocationID; }

// Sets bit C (this thread's candidate) of a list the thread's HIT is in.
void add_hits(uint c, bvec2 hit) {
  uvec4 a = subgroupBallot(hit.x), b = subgroupBallot(hit.y);
  if (!subgroupElect()) return;
  uint first = c - gl_SubgroupInvocationID, shift = first % 32;  // the subgroup's first; 0 if size >= 32
  for (uint k = 0; k < max(gl_SubgroupSize / 32, 1u); ++k) {
    if (a[k] != 0u) atomicOr(list_a[first / 32 + k], a[k] << shift);
    if (b[k] != 0u) atomicOr(list_b[first / 32 + k], b[k] << shift);
  }
}
#else
uint candidate_lane() { return gl_LocalInvocationIndex; }

void add_hits(uint c, bvec2 hit) {
  if (hit.x) atomicOr(list_a[c / 32], 1u << (c % 32));
  if (hit.y) atomicOr(list_b[c / 32], 1u << (c % 32));
}
#endif

// Culls candidates [batch, batch + size) of LIST into the two lists (cleared first), THREADS
// candidates a round; every thread takes part in every round, as the ballots need.
void cull_batch(TileCulling t, uint list, uint batch, uint size) {
  uint tid = gl_LocalInvocationIndex, lane = candidate_lane();
  for (uint w = tid; w < (size + 31) / 32; w += THREADS) list_a[w] = 0u, list_b[w] = 0u;
  barrier();
  for (uint round = 0; round < size; round += THREADS) {
    uint c = round + lane;
    add_hits(c, c < size ? cull_candidate(t, candidate_vpl(list, batch + c)) : bvec2(false));
  }
  barrier();
}

// Adds VPL J's exact Russian-roulette estimate at surface S to SUM.
void shade_vpl(inout vec3 sum, inout uvec4 counted, Surface s, uint j, bool fixed_range) {
  Vpl v = vpls[j];
  Contribution c = surface_contribution(s, v, frame.culling.y);
  bool ok;
  sum += rr_estimate(c, xi_of(v), frame.culling.x, fixed_range, ok);
  if (STATS == 1) counted = count_vpl(counted, v, ok);
}

// The pixel test's lists: each list's bits of a batch of SIZE candidates as ascending entries,
// word W's at the popcount of the words before it.
void list_entries(uint size) {
  uint words = (size + 31) / 32;
  for (uint w = gl_LocalInvocationIndex; w < words; w += THREADS) {
    uint a = 0u, b = 0u;
    for (uint v = 0; v < w; ++v) a += bitCount(list_a[v]), b += bitCount(list_b[v]);
    for (uint bits = list_a[w]; bits != 0u; bits &= bits - 1u) entries_a[a++] = w * 32 + findLSB(bits);
    for (uint bits = list_b[w]; bits != 0u; bits &= bits - 1u) entries_b[b++] = w * 32 + findLSB(bits);
    if (w == words - 1) count_a = a, count_b = b;
  }
  barrier();
}

// Adds the batch's VPLs of one pixel's list (B beyond HALF_Z) to SUM, in ascending order: candidate
// BATCH + b of LIST is bit b of the lists. With the pixel test a pixel takes its list 32 entries
// at a time, marks those whose volume holds its point, then shades the marked: each lane of a
// SIMD row walks only its own marks, where a test inside one shared walk ran the exact test
// whenever any lane's point was inside: 675 -> 402 ms on roughness-plane (alpha 0.1) and
// 758 -> 517 ms on glossy-ring (lavapipe, 640x360, RSM 128, medians of 4 alternated runs).
void shade_batch(inout vec3 sum, inout uvec4 counted, Surface s, float depth, float half_z, uint list, uint batch,
                 uint size) {
  if (!(depth > 0.0)) return;
  bool in_b = depth > half_z;
  bool fixed_range = (frame.vpl.z & SLC_FLAG_FIXED_RANGE) != 0;
  if (PIXEL_TEST == 1u) {
    uint count = in_b ? count_b : count_a;
    if (STATS == 1) atomicAdd(work[2], count);
    for (uint first = 0; first < count; first += 32) {
      uint marks = 0u;
      for (uint k = 0; k < min(32u, count - first); ++k) {
        uint j = candidate_vpl(list, batch + (in_b ? entries_b[first + k] : entries_a[first + k]));
        if (inside_bounds(bounds[j], s.p) && in_front_of_vpl(vpls[j].pos.xyz, vpls[j].normal.xyz, s.p))
          marks |= 1u << k;
      }
      for (; marks != 0u; marks &= marks - 1u) {
        uint k = first + findLSB(marks);
        shade_vpl(sum, counted, s, candidate_vpl(list, batch + (in_b ? entries_b[k] : entries_a[k])), fixed_range);
      }
    }
    return;
  }
  for (uint w = 0; w < (size + 31) / 32; ++w) {
    uint bits = in_b ? list_b[w] : list_a[w];
    for (; bits != 0u; bits &= bits - 1u)
      shade_vpl(sum, counted, s, candidate_vpl(list, batch + w * 32 + findLSB(bits)), fixed_range);
  }
}

void main() {
  uint n = frame.screen.z, tid = gl_LocalInvocationIndex;
  uvec2 sub_size = frame.shading.zw;
  uvec2 tiles = (sub_size + TILE - 1) / TILE;  // per sub-image: tiles never straddle two
  uvec2 group = gl_WorkGroupID.xy + uvec2(0, band.first_row);
  uvec2 sub = group / tiles, origin = (group % tiles) * TILE;
  if (tid == 0) {
    depth_min = FLOAT_INF_BITS, depth_max = 0u, depth_max2 = 0u, depth_min2 = FLOAT_INF_BITS;
    bins_a = 0u, bins_b = 0u;
    slab_a_lo = slab_b_lo = 0xffffffffu, slab_a_hi = slab_b_hi = 0u;
    covered = 0u;
    count_a = 0u, count_b = 0u;
  }
  barrier();

  uint index[PIXELS];   // shading-layout index, or NO_PIXEL
  float depth[PIXELS];  // 0: no geometry or no pixel
  for (uint i = 0; i < PIXELS; ++i) {
    uint k = tid + i * THREADS;
    uvec2 p = origin + uvec2(k % TILE, k / TILE), sp = sub * sub_size + p;
    bool inside = k < TILE * TILE && p.x < sub_size.x && p.y < sub_size.y;
    index[i] = inside ? sp.y * frame.shading.x + sp.x : NO_PIXEL;
    depth[i] = inside ? samples[index[i]].pos_depth.w : 0.0;
    if (depth[i] > 0.0) {
      atomicMin(depth_min, floatBitsToUint(depth[i]));
      atomicMax(depth_max, floatBitsToUint(depth[i]));
      if (STATS == 1) atomicAdd(covered, 1u);
    }
  }
  bool slab = (TESTS & SLC_TILE_TEST_SLAB) != 0u;
  if (slab && tid == 0) slab_n = depth[0] > 0.0 ? samples[index[0]].normal_mat.xyz : vec3(0.0);
  barrier();
  float z_min = uintBitsToFloat(depth_min), z_max = uintBitsToFloat(depth_max);
  if (!(z_max > 0.0)) {  // no geometry in the tile: nothing to cull or shade
    for (uint i = 0; i < PIXELS; ++i) {
      if (index[i] == NO_PIXEL) continue;
      shading[index[i]] = vec4(0.0, 0.0, 0.0, 1.0);
      if (STATS == 1) stats[index[i]] = uvec4(0);
    }
    return;
  }
  // Modified Half-Z: the farthest depth at or before halfZ and the nearest beyond it.
  float half_z = 0.5 * (z_min + z_max), bin_scale = depth_bin_scale(z_min, z_max, BINS);
  for (uint i = 0; i < PIXELS; ++i) {
    if (!(depth[i] > 0.0)) continue;
    uint bin = BINS > 0u ? 1u << depth_bin(depth[i], z_min, bin_scale, BINS) : 0u;
    uint along = slab ? ordered_bits(dot(slab_n, samples[index[i]].pos_depth.xyz)) : 0u;
    if (depth[i] <= half_z) {
      atomicMax(depth_max2, floatBitsToUint(depth[i]));
      if (BINS > 0u) atomicOr(bins_a, bin);
      if (slab) atomicMin(slab_a_lo, along), atomicMax(slab_a_hi, along);
    } else {
      atomicMin(depth_min2, floatBitsToUint(depth[i]));
      if (BINS > 0u) atomicOr(bins_b, bin);
      if (slab) atomicMin(slab_b_lo, along), atomicMax(slab_b_hi, along);
    }
  }
  barrier();
  vec2 depth_a = tile_depth_range(z_min, uintBitsToFloat(depth_max2));
  bool has_b = depth_min2 != FLOAT_INF_BITS;
  vec2 depth_b = tile_depth_range(uintBitsToFloat(depth_min2), z_max);

  // The tile's screen rectangle: sub-image pixel u is screen pixel u N + sub.x.
  uvec2 last = min(origin + TILE, sub_size) - 1;
  vec4 slopes = tile_slopes(origin * n + sub, last * n + sub + 1, frame.screen.xy, frame.proj.xy);
  TileFrustum frustum = tile_frustum(slopes);

  Surface surface[PIXELS];
  vec3 sum[PIXELS];
  uvec4 counted[PIXELS];
  for (uint i = 0; i < PIXELS; ++i) {
    if (depth[i] > 0.0) {
      GSample g = samples[index[i]];
      surface[i] = make_surface(g, materials[uint(g.normal_mat.w)], frame.eye.xyz);
    }
    sum[i] = vec3(0.0), counted[i] = uvec4(0u);
  }

  uint subset = SLC_COUNT_SUBSETS + sub.x + n * sub.y, stride = n * n;
  uint list = counts[subset], size = counts[subset + 1] - list, batch = 0;
  if (GROUP > 0u) {  // the group's list: groups of GROUP x GROUP tiles, row-major over the sub-images
    uvec2 per_sub = (tiles + GROUP - 1) / GROUP, g = sub * per_sub + origin / (TILE * GROUP);
    uint id = g.y * per_sub.x * n + g.x;
    list = id * CAPACITY, size = group_counts[id];
  }
  if (STATS == 1 && tid == 0) atomicAdd(work[0], size), atomicAdd(work[1], covered);
  vec2 slab_a = vec2(from_ordered_bits(slab_a_lo), from_ordered_bits(slab_a_hi));
  vec2 slab_b = has_b ? vec2(from_ordered_bits(slab_b_lo), from_ordered_bits(slab_b_hi)) : vec2(0.0);
  TileCulling culling = TileCulling(frustum, depth_a, depth_b, has_b, bins_a, bins_b, z_min, bin_scale,
                                    slab ? slab_n : vec3(0.0), slab ? slab_a : vec2(0.0), slab ? slab_b : vec2(0.0));
  // The last batch (for most tiles the only one) runs after the loop, not in it: on lavapipe a
  // barrier is a coroutine suspend, and with every batch inside a loop around barriers this
  // pass ran 1.3x slower (640x360), the loop's state apparently kept in the coroutine frame.
  for (; batch + BATCH < size; batch += BATCH) {
    cull_batch(culling, list, batch, BATCH);
    if (PIXEL_TEST == 1u) list_entries(BATCH);
    for (uint i = 0; i < PIXELS; ++i) shade_batch(sum[i], counted[i], surface[i], depth[i], half_z, list, batch, BATCH);
    barrier();  // the lists are read before the next batch clears them
  }
  cull_batch(culling, list, batch, size - batch);
  if (PIXEL_TEST == 1u) list_entries(size - batch);
  for (uint i = 0; i < PIXELS; ++i)
    shade_batch(sum[i], counted[i], surface[i], depth[i], half_z, list, batch, size - batch);

  for (uint i = 0; i < PIXELS; ++i) {
    if (index[i] == NO_PIXEL) continue;
    shading[index[i]] = vec4(sum[i] * float(stride), 1.0);
    if (STATS == 1) stats[index[i]] = counted[i];
  }
}
