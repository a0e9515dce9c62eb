#version 460
#extension GL_GOOGLE_include_directive : require
// Test only (tests/test_glsl_mirror.cpp): evaluates every shared function of slc_math.glsl on
// one input record per thread; the test evaluates slc_math.h in float on the same records.
#include "slc_math.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

struct MirrorIn {
  Vpl vpl;       // the VPL, packed as the front end packs it
  vec4 p;        // receiver position xyz, w dmin
  vec4 n;        // receiver normal xyz, w receiver GGX alpha
  vec4 wv;       // receiver view direction xyz, w scene extent
  vec4 kd;       // receiver albedo rgb, w delta
  vec4 f0;       // receiver F0 rgb, w the glossy volumes (SLC_BOUNDS_*)
  vec4 scalars;  // x cos_h, y cos_b, z cos_d, w spot cos_theta
  vec4 more;     // x xi, y flux_bar of the range helpers, z beam, w cutoff
  vec4 probe;    // xyz a second point for inside_bounds
  uvec4 ids;     // x seed, y j
};

struct MirrorOut {
  vec4 o[10];
  VplBounds bounds;
};

layout(binding = 0) readonly buffer Inputs { MirrorIn inputs[]; };
layout(binding = 1) writeonly buffer Outputs { MirrorOut outputs[]; };
layout(push_constant) uniform Push { uint count; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  MirrorIn m = inputs[i];
  VplData v = unpack_vpl(m.vpl);
  float alpha = m.vpl.normal.w, cos_i = m.vpl.wi.w, xi = m.more.x, delta = m.kd.w, dmin = m.p.w;
  MirrorOut r;
  for (int k = 0; k < 10; ++k) r.o[k] = vec4(0.0);

  r.o[0] = vec4(vpl_xi(m.ids.x, m.ids.y), ggx_d(m.scalars.x, alpha), ggx_g1_over_cos(cos_i, alpha),
                ggx_f_cos(cos_i, m.scalars.y, m.scalars.x, alpha));
  r.o[1] = vec4(fresnel_schlick(m.vpl.f0.xyz, m.scalars.z), spot_falloff(m.scalars.w, m.more.z, m.more.w));

  vec3 dv = m.p.xyz - v.pos;
  vec3 w = dot(dv, dv) > 0.0 ? normalize(dv) : v.normal;
  r.o[2] = vec4(vpl_intensity(v, w), diffuse_range(m.more.y, delta, xi));
  r.o[3] = vec4(surface_f_cos(m.n.xyz, -w, m.wv.xyz, m.kd.rgb, m.f0.rgb, m.n.w),
                ggx_range(m.more.y, cos_i, max(alpha, SLC_ALPHA_MIN), delta, xi));

  Contribution c = vpl_contribution(v, m.p.xyz, m.n.xyz, m.wv.xyz, m.kd.rgb, m.f0.rgb, m.n.w, dmin);
  r.o[4] = vec4(c.c, c.d2);
  bool ok, ok_fixed;
  r.o[5] = vec4(rr_estimate(c, xi, delta, false, ok), c.ibar);
  r.o[6].xyz = rr_estimate(c, 1.0, delta, true, ok_fixed);
  // rr_weight is 1 / P(z) of a survivor: evaluated where the test accepts (ibar > 0).
  r.o[6].w = ok ? rr_weight(delta, c.d2, c.ibar, false) : 0.0;
  VplBounds b = vpl_bounds(v, xi, delta, m.wv.w, uint(m.f0.w));
  r.o[7] = vec4(float(rr_accept(xi, delta, c.d2, c.ibar)), float(ok_fixed), float(inside_bounds(b, m.p.xyz)),
                ok_fixed ? rr_weight(delta, c.d2, c.ibar, true) : 0.0);
  float range = diffuse_range(m.more.y, delta, xi);
  Spheroid s = ggx_spheroid(r.o[3].w, max(alpha, SLC_ALPHA_MIN));
  r.o[8] = vec4(diffuse_sphere_offset(range), diffuse_sphere_radius(range), s.a, s.b);
  r.o[9] = vec4(s.e, float(inside_bounds(b, m.probe.xyz)), float(ok), float(in_front_of_vpl(m.vpl.pos.xyz, m.vpl.normal.xyz, m.p.xyz)));
  r.bounds = b;
  outputs[i] = r;
}
