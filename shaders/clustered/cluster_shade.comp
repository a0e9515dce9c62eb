#version 460
#extension GL_GOOGLE_include_directive : require
// Each shading pixel walks the mask of its cluster (sub-image tile, slice of its view depth) for
// the current batch with the stochastic estimate of vpl_sum.comp, term for term and in the same
// (VPL index) order: the running sum and counts carry over from batch to batch in the shading and
// stats buffers (a float stored and loaded is unchanged), and the last batch scales by N^2.
#include "cluster_common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;
layout(constant_id = 0) const uint STATS = 0;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Materials { Material materials[]; };
layout(binding = 3) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 4) readonly buffer Counts { uint counts[]; };
layout(binding = 5) buffer Shading { vec4 shading[]; };
layout(binding = 6) buffer Stats { uvec4 stats[]; };  // per lobe: VPLs tested, accepted
layout(binding = 7) readonly buffer Members { uint members[]; };  // per cluster: B / 32 words
layout(push_constant) uniform Push { ClusterPush pc; };

void main() {
  uvec2 sp = gl_GlobalInvocationID.xy + uvec2(0, pc.rows.x);
  if (sp.x >= frame.shading.x || sp.y >= pc.rows.y) return;
  uint index = sp.y * frame.shading.x + sp.x;
  bool first = pc.draw.z == 1u, last = pc.draw.w == 1u;
  GSample g = samples[index];
  vec3 sum = first ? vec3(0.0) : shading[index].rgb;
  uvec4 counted = first || STATS == 0u ? uvec4(0u) : stats[index];
  if (g.pos_depth.w > 0.0) {
    Surface s = make_surface(g, materials[uint(g.normal_mat.w)], frame.eye.xyz);
    uint n = frame.screen.z, subset = subset_of(sp, frame.shading, n);
    bool fixed_range = (frame.vpl.z & SLC_FLAG_FIXED_RANGE) != 0;
    uvec2 sub = sp / frame.shading.zw;
    uvec2 tile = (sp - sub * frame.shading.zw) / pc.grid.w;
    float depth = -(frame.view * vec4(s.p, 1.0)).z;
    uint c = cluster_index(subset, tile, depth_slice(depth, frame.proj, pc.grid.z), pc.grid);
    uint batch_first = counts[SLC_COUNT_SUBSETS + subset] + pc.batch.x;  // VPL of the batch's bit 0
    for (uint w = 0u; w < pc.batch.z; ++w) {
      for (uint bits = members[c * pc.batch.z + w]; bits != 0u; bits &= bits - 1u) {
        uint j = batch_first + w * 32u + uint(findLSB(bits));
        Vpl v = vpls[j];
        Contribution con = surface_contribution(s, v, frame.culling.y);
        bool ok;
        sum += rr_estimate(con, xi_of(v), frame.culling.x, fixed_range, ok);
        if (STATS == 1u) counted = count_vpl(counted, v, ok);
      }
    }
    if (last) sum *= float(n * n);
  }
  shading[index] = vec4(sum, 1.0);
  if (STATS == 1u) stats[index] = counted;
}
