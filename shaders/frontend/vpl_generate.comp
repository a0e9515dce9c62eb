#version 460
#extension GL_GOOGLE_include_directive : require
// One RSM texel -> up to two VPL candidates (diffuse, glossy) at slots LOBES texel_slot(t) + lobe
// (subset-major). A lobe with no energy leaves its slot zero; vpl_compact.comp packs the rest in order.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;
layout(constant_id = 0) const uint DIFFUSE_ON = 1;
layout(constant_id = 1) const uint GLOSSY_ON = 1;
const uint LOBES = DIFFUSE_ON + GLOSSY_ON;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1, rgba32f) uniform readonly image2D rsm_pos;
layout(binding = 2, rgba32f) uniform readonly image2D rsm_normal;
layout(binding = 3) readonly buffer Materials { Material materials[]; };
layout(binding = 4) writeonly buffer Candidates { Vpl candidates[]; };
layout(binding = 5) buffer Counts { uint counts[]; };  // [3]: texels that made no VPL

void main() {
  uint n = frame.screen.w, subsets = frame.screen.z * frame.screen.z, padded = (n + subsets - 1u) / subsets * subsets;
  uvec2 t = gl_GlobalInvocationID.xy;
  if (t.x >= padded || t.y >= n) return;
  uint slot = LOBES * texel_slot(t, n, frame.screen.z, frame.vpl.w);
  for (uint l = 0; l < LOBES; ++l) candidates[slot + l] = Vpl(vec4(0), vec4(0), vec4(0), vec4(0), vec4(0));
  if (t.x >= n) return;  // past the RSM's edge, in its row's last run: the slots stay empty

  vec4 pos = imageLoad(rsm_pos, ivec2(t));
  vec4 nrm = imageLoad(rsm_normal, ivec2(t));
  // Incident flux of the texel: I(theta) times its solid angle. On the image plane at unit
  // distance the texel is a square of side 2 tan(cutoff) / n at (x, y); its solid angle is
  // side^2 / (1 + x^2 + y^2)^(3/2) (exact to second order in the side).
  float tan_c = frame.light_pos.w;
  float side = 2.0 * tan_c / float(n);
  vec2 xy = (vec2(t) + 0.5) * side - tan_c;
  float r2 = 1.0 + dot(xy, xy);
  float solid_angle = side * side / (r2 * sqrt(r2));
  float cos_theta = 1.0 / sqrt(r2);
  vec3 phi = frame.light_intensity.rgb * spot_falloff(cos_theta, frame.spot.x, frame.spot.y) * solid_angle;

  vec3 wi = normalize(frame.light_pos.xyz - pos.xyz);
  float cos_i = dot(nrm.xyz, wi);
  bool lit = pos.w > 0.0 && cos_i > 0.0 && max3(phi) > 0.0 && !any(isnan(pos)) && !any(isinf(pos));
  Material m = materials[uint(nrm.w)];
  bool made = false;
  if (lit && DIFFUSE_ON == 1 && max3(m.kd_alpha.rgb) > 0.0) {
    candidates[slot] = Vpl(vec4(pos.xyz, SLC_KIND_DIFFUSE), vec4(nrm.xyz, 1.0), vec4(wi, cos_i),
                           vec4(phi * m.kd_alpha.rgb, 0.0), vec4(0.0));
    made = true;
  }
  if (lit && GLOSSY_ON == 1 && max3(m.f0.rgb) > 0.0) {
    candidates[slot + LOBES - 1] = Vpl(vec4(pos.xyz, SLC_KIND_GLOSSY), vec4(nrm.xyz, max(m.kd_alpha.w, SLC_ALPHA_MIN)),
                                       vec4(wi, cos_i), vec4(phi, 0.0), m.f0);
    made = true;
  }
  if (!made) atomicAdd(counts[3], 1);
}
