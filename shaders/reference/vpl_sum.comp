#version 460
#extension GL_GOOGLE_include_directive : require
// No culling: every VPL of the pixel's subset, scaled by N^2. EXACT sums c(z) (the reference);
// otherwise the Russian-roulette estimate c~(z) that every culling backend must reproduce.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;
layout(constant_id = 0) const uint EXACT = 1;
layout(constant_id = 1) const uint STATS = 0;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Materials { Material materials[]; };
layout(binding = 3) readonly buffer Vpls { Vpl vpls[]; };
layout(binding = 4) readonly buffer Counts { uint counts[]; };
layout(binding = 5) writeonly buffer Shading { vec4 shading[]; };
layout(binding = 6) writeonly buffer Stats { uvec4 stats[]; };  // per lobe: VPLs tested, accepted (common.glsl)
// The rows of this dispatch: a long pass is split into bounded submits (vpl_sum.cpp).
layout(push_constant) uniform Band { uint first_row, end_row; } band;

void main() {
  uvec2 sp = gl_GlobalInvocationID.xy + uvec2(0, band.first_row);
  if (sp.x >= frame.shading.x || sp.y >= band.end_row) return;
  uint index = sp.y * frame.shading.x + sp.x;
  GSample g = samples[index];
  vec3 sum = vec3(0.0);
  uvec4 counted = uvec4(0);
  if (g.pos_depth.w > 0.0) {
    Surface s = make_surface(g, materials[uint(g.normal_mat.w)], frame.eye.xyz);
    uint n = frame.screen.z, subset = SLC_COUNT_SUBSETS + subset_of(sp, frame.shading, n);
    bool fixed_range = (frame.vpl.z & SLC_FLAG_FIXED_RANGE) != 0;
    for (uint j = counts[subset], end = counts[subset + 1]; j < end; ++j) {
      Vpl v = vpls[j];
      Contribution c = surface_contribution(s, v, frame.culling.y);
      bool ok = true;
      if (EXACT == 1) sum += c.c;
      else sum += rr_estimate(c, xi_of(v), frame.culling.x, fixed_range, ok);
      if (STATS == 1) counted = count_vpl(counted, v, ok);
    }
    sum *= float(n * n);
  }
  shading[index] = vec4(sum, 1.0);
  if (STATS == 1) stats[index] = counted;
}
