#version 460
#extension GL_GOOGLE_include_directive : require
// The floor of culling with these bounding volumes, in stats frames only: per shading pixel and
// lobe, the VPLs of its subset whose volume, clipped by the VPL's tangent plane, holds the pixel's
// point. A backend that culls with
// the volumes (any tile, cluster or proxy) tests at least these at the pixel, and the exact test
// accepts at most these (the volumes are conservative), so tested / floor is a backend's culling
// slack and floor / accepted the volumes' own. Counts only: untimed work, no shading.
//
// One group per 8 x 8 pixels of a sub-image (they share a subset): the group first keeps the VPLs
// whose bounding sphere meets the box of its pixels' points, CHUNK candidates at a time, and each
// pixel then tests only those; at 1920x1080 with RSM 256 testing every VPL at every pixel took
// 40 s on lavapipe. A volume lies in its sphere, and the sphere's slack covers the float error of
// inside_bounds (its rows' offsets cancel against positions up to |p| / radius), so the count is
// that of inside_bounds over the whole subset.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;
const uint THREADS = SLC_GROUP_2D * SLC_GROUP_2D;
const uint CHUNK = 4 * THREADS;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 3) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 4) readonly buffer Counts { uint counts[]; };
layout(binding = 5) writeonly buffer Floor { uvec2 floor_counts[]; };  // diffuse, glossy

shared uint box_lo[3], box_hi[3];  // of the group's points, as ordered_bits
shared uint kept_count;
shared uint kept[CHUNK];

void main() {
  uint n = frame.screen.z, tid = gl_LocalInvocationIndex;
  uvec2 sub_size = frame.shading.zw, tiles = (sub_size + SLC_GROUP_2D - 1) / SLC_GROUP_2D;
  uvec2 sub = gl_WorkGroupID.xy / tiles, p = (gl_WorkGroupID.xy % tiles) * SLC_GROUP_2D + gl_LocalInvocationID.xy;
  bool pixel = p.x < sub_size.x && p.y < sub_size.y;
  uvec2 sp = sub * sub_size + p;
  uint index = sp.y * frame.shading.x + sp.x;
  vec4 point = pixel ? samples[index].pos_depth : vec4(0.0);
  bool covered = point.w > 0.0;
  if (tid < 3) box_lo[tid] = 0xffffffffu, box_hi[tid] = 0u;
  barrier();
  for (uint k = 0; k < 3 && covered; ++k)
    atomicMin(box_lo[k], ordered_bits(point[k])), atomicMax(box_hi[k], ordered_bits(point[k]));
  barrier();
  uvec2 inside = uvec2(0u);
  if (box_lo[0] <= box_hi[0]) {  // some pixel has geometry (the same for every thread)
    vec3 lo = vec3(from_ordered_bits(box_lo[0]), from_ordered_bits(box_lo[1]), from_ordered_bits(box_lo[2]));
    vec3 hi = vec3(from_ordered_bits(box_hi[0]), from_ordered_bits(box_hi[1]), from_ordered_bits(box_hi[2]));
    float reach = length(max(abs(lo), abs(hi)));
    uint subset = SLC_COUNT_SUBSETS + sub.x + n * sub.y, end = counts[subset + 1];
    for (uint base = counts[subset]; base < end; base += CHUNK) {
      if (tid == 0) kept_count = 0u;
      barrier();
      for (uint j = base + tid; j < min(base + CHUNK, end); j += THREADS) {
        vec4 s = bounds[j].sphere;
        vec3 e = max(lo - s.xyz, 0.0) + max(s.xyz - hi, 0.0);
        float r = abs(s.w) * 1.001 + 1e-5 * (length(s.xyz) + reach);
        if (dot(e, e) <= r * r) kept[atomicAdd(kept_count, 1u)] = j;
      }
      barrier();
      for (uint k = 0; k < kept_count && covered; ++k) {
        uint j = kept[k];
        Vpl v = vpls[j];
        if (inside_bounds(bounds[j], point.xyz) && in_front_of_vpl(v.pos.xyz, v.normal.xyz, point.xyz))
          inside += v.pos.w == SLC_KIND_GLOSSY ? uvec2(0u, 1u) : uvec2(1u, 0u);
      }
      barrier();  // the list is read before the next chunk clears it
    }
  }
  if (pixel) floor_counts[index] = inside;
}
