// What every pass shares: the frame constants, the shading-layout mapping and the surface
// record a backend shades with.
#ifndef SLC_COMMON_GLSL
#define SLC_COMMON_GLSL
#include "slc_math.glsl"

struct Surface {
  vec3 p, n, wv, kd, f0;
  float alpha;
};

Surface make_surface(GSample g, Material m, vec3 eye) {
  Surface s;
  s.p = g.pos_depth.xyz; s.n = g.normal_mat.xyz; s.wv = normalize(eye - s.p);
  s.kd = m.kd_alpha.rgb; s.alpha = max(m.kd_alpha.w, SLC_ALPHA_MIN); s.f0 = m.f0.rgb;
  return s;
}

// Exact contribution of VPL V at surface S.
Contribution surface_contribution(Surface s, Vpl v, float dmin) {
  return vpl_contribution(unpack_vpl(v), s.p, s.n, s.wv, s.kd, s.f0, s.alpha, dmin);
}

// Interleaved sampling: shading pixel (sx, sy) lies in sub-image (sx / sub_w, sy / sub_h),
// which shades VPL subset (sx / sub_w) + N (sy / sub_h). N = 1 is the plain screen.
uint subset_of(uvec2 sp, uvec4 shading, uint n) { return (sp.x / shading.z) + n * (sp.y / shading.w); }

// Screen pixel -> shading-layout index.
uint shading_index(uvec2 xy, uvec4 shading, uint n) {
  uvec2 sp = uvec2((xy.x % n) * shading.z + xy.x / n, (xy.y % n) * shading.w + xy.y / n);
  return sp.y * shading.x + sp.x;
}

#endif
