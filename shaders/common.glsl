// What every pass shares: the frame constants, the shading-layout mapping and the surface
// record a backend shades with.
#ifndef SLC_COMMON_GLSL
#define SLC_COMMON_GLSL
#include "slc_math.glsl"

struct Surface {
  vec3 p, n, wv, kd, f0;
  float alpha;
  int ndf;  // of the glossy lobe (SLC_NDF_*)
};

Surface make_surface(GSample g, Material m, vec3 eye) {
  Surface s;
  s.p = g.pos_depth.xyz; s.n = g.normal_mat.xyz; s.wv = normalize(eye - s.p);
  s.kd = m.kd_alpha.rgb; s.alpha = max(m.kd_alpha.w, SLC_ALPHA_MIN); s.f0 = m.f0.rgb;
  s.ndf = int(m.f0.w);
  return s;
}

// Float bits as a uint that orders like the float, negative ones included: shared-memory bounds of
// signed values by uint atomics (tile_cull.comp's slab, vpl_floor.comp's box).
uint ordered_bits(float f) {
  uint u = floatBitsToUint(f);
  return (u & 0x80000000u) != 0u ? ~u : u | 0x80000000u;
}
float from_ordered_bits(uint u) { return uintBitsToFloat((u & 0x80000000u) != 0u ? u & 0x7fffffffu : ~u); }

// The xi of VPL V, stored with it by vpl_bounds.comp (config.h: Vpl.flux.w).
float xi_of(Vpl v) { return v.flux.w; }

// Exact contribution of VPL V at surface S.
Contribution surface_contribution(Surface s, Vpl v, float dmin) {
  return vpl_contribution(unpack_vpl(v), s.p, s.n, s.wv, s.kd, s.f0, s.alpha, dmin, s.ndf);
}

// Interleaved sampling: shading pixel (sx, sy) lies in sub-image (sx / sub_w, sy / sub_h),
// which shades VPL subset (sx / sub_w) + N (sy / sub_h). N = 1 is the plain screen.
uint subset_of(uvec2 sp, uvec4 shading, uint n) { return (sp.x / shading.z) + n * (sp.y / shading.w); }

// Stats frames count, per shading pixel and per lobe, the VPLs a backend tests (evaluates the
// exact contribution of, after all of its culling) and those the exact test accepts:
// (diffuse tested, diffuse accepted, glossy tested, glossy accepted). Tested - accepted are the
// false positives, defined so for every backend.
uvec4 count_vpl(uvec4 counted, Vpl v, bool accepted) {
  uvec2 add = uvec2(1u, uint(accepted));
  return counted + (v.pos.w == SLC_KIND_GLOSSY ? uvec4(0u, 0u, add) : uvec4(add, 0u, 0u));
}

// Interleaved sampling of the VPLs, per RSM texel (both lobes of a texel share its subset): texel
// t falls in subset (t.x + g t.y) mod N^2, a rank-1 lattice. Every run of N^2 texels along a row
// holds each subset once and each row shifts the pattern by g, the integer nearest N^2 / phi that
// is coprime with N^2 (FrameData.vpl.w), so a subset spreads evenly over the RSM in 2D: neither a
// set of rows or columns, nor an axis-aligned lattice that aliases with axis-aligned walls. The
// texel's rank in its subset is (row, run), so the candidate slots of a subset are contiguous:
// slot LOBES (subset * rsm * runs + t.y * runs + t.x / N^2) + lobe, runs = ceil(rsm / N^2).
uint texel_slot(uvec2 t, uint rsm, uint n, uint g) {
  uint subsets = n * n, runs = (rsm + subsets - 1u) / subsets;
  uint subset = (t.x + g * t.y) % subsets;
  return subset * rsm * runs + t.y * runs + t.x / subsets;
}

// Screen pixel -> shading-layout index.
uint shading_index(uvec2 xy, uvec4 shading, uint n) {
  uvec2 sp = uvec2((xy.x % n) * shading.z + xy.x / n, (xy.y % n) * shading.w + xy.y / n);
  return sp.y * shading.x + sp.x;
}

#endif
