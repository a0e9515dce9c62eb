#version 460
#extension GL_GOOGLE_include_directive : require
// Each shading pixel walks the list of its cluster (sub-image tile, slice of its view depth) with
// the stochastic estimate of vpl_sum.comp, term for term and in the same (VPL index) order.
#include "cluster_common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;
layout(constant_id = 0) const uint STATS = 0;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Materials { Material materials[]; };
layout(binding = 3) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 4) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 5) readonly buffer Counts { uint counts[]; };
layout(binding = 6) writeonly buffer Shading { vec4 shading[]; };
layout(binding = 7) writeonly buffer Stats { uvec4 stats[]; };  // per lobe: VPLs tested, accepted
layout(binding = 8) readonly buffer Heads { uint heads[]; };
layout(binding = 9) readonly buffer Nodes { uvec2 nodes[]; };
layout(binding = 10) readonly buffer Overflowed { uint overflowed[]; };
layout(push_constant) uniform Push { ClusterPush pc; };

Surface s;
vec3 sum;
uvec4 counted;

void add_vpl(uint j, bool fixed_range) {
  Vpl v = vpls[j];
  Contribution c = surface_contribution(s, v, frame.culling.y);
  bool ok;
  sum += rr_estimate(c, bounds[j].shape.z, frame.culling.x, fixed_range, ok);
  if (STATS == 1u) counted = count_vpl(counted, v, ok);
}

void main() {
  uvec2 sp = gl_GlobalInvocationID.xy;
  if (sp.x >= frame.shading.x || sp.y >= frame.shading.y) return;
  uint index = sp.y * frame.shading.x + sp.x;
  GSample g = samples[index];
  sum = vec3(0.0);
  counted = uvec4(0u);
  if (g.pos_depth.w > 0.0) {
    s = make_surface(g, materials[uint(g.normal_mat.w)], frame.eye.xyz);
    uint n = frame.screen.z, subset = subset_of(sp, frame.shading, n);
    bool fixed_range = (frame.vpl.z & SLC_FLAG_FIXED_RANGE) != 0;
    uvec2 sub = sp / frame.shading.zw;
    uvec2 tile = (sp - sub * frame.shading.zw) / pc.grid.w;
    float depth = -(frame.view * vec4(s.p, 1.0)).z;
    uint c = cluster_index(subset, tile, depth_slice(depth, frame.proj, pc.grid.z), pc.grid);
    if (overflowed[c] != 0u) {
      uint first = SLC_COUNT_SUBSETS + subset;
      for (uint j = counts[first], end = counts[first + 1]; j < end; ++j) add_vpl(j, fixed_range);
    } else {
      for (uint node = heads[c]; node != CLUSTER_NONE; node = nodes[node].y) add_vpl(nodes[node].x, fixed_range);
    }
    sum *= float(n * n);
  }
  shading[index] = vec4(sum, 1.0);
  if (STATS == 1u) stats[index] = counted;
}
