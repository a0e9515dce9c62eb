#version 460
#extension GL_GOOGLE_include_directive : require
// Test only (tests/test_beckmann_gpu.cpp): evaluates the Beckmann and Blinn-Phong functions of slc_math.glsl, and the
// shared functions that take an NDF, on one input record per thread; the test evaluates
// slc_math.h in float on the same records.
#include "slc_math.glsl"
layout(local_size_x = SLC_GROUP_1D) in;

struct BeckmannIn {
  Vpl vpl;       // the VPL, packed as the front end packs it (f0.w: its NDF)
  vec4 p;        // receiver position xyz, w dmin
  vec4 n;        // receiver normal xyz, w receiver alpha
  vec4 wv;       // receiver view direction xyz, w receiver NDF
  vec4 kd;       // receiver albedo rgb, w delta
  vec4 f0;       // receiver F0 rgb, w xi
  vec4 scalars;  // x cos_a, y cos_b, z sin2_h, w alpha of the scalar functions
  vec4 more;     // x cos_h, y NDF of the scalar dispatch
};

struct BeckmannOut {
  vec4 o[7];
};

layout(binding = 0) readonly buffer Inputs { BeckmannIn inputs[]; };
layout(binding = 1) writeonly buffer Outputs { BeckmannOut outputs[]; };
layout(push_constant) uniform Push { uint count; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  BeckmannIn m = inputs[i];
  VplData v = unpack_vpl(m.vpl);
  float cos_a = m.scalars.x, cos_b = m.scalars.y, sin2 = m.scalars.z, alpha = m.scalars.w, cos_h = m.more.x;
  int ndf = int(m.more.y), ndf_r = int(m.wv.w);
  float xi = m.f0.w, delta = m.kd.w, dmin = m.p.w;
  BeckmannOut r;
  r.o[0] = vec4(beckmann_d_sin2(sin2, alpha), beckmann_cos_lambda(cos_a, alpha),
                beckmann_f_cos_sin2(cos_a, cos_b, sin2, alpha), microfacet_f_cos(SLC_NDF_BECKMANN, cos_a, cos_b, cos_h, alpha));
  vec3 dv = m.p.xyz - v.pos;
  vec3 w = dot(dv, dv) > 0.0 ? normalize(dv) : v.normal;
  r.o[1] = vec4(vpl_intensity(v, w), microfacet_f_cos_sin2(ndf, cos_a, cos_b, sin2, alpha));
  r.o[2] = vec4(lobe_intensity(v, w, SLC_NDF_GGX), microfacet_f_cos(ndf, cos_a, cos_b, cos_h, alpha));
  Contribution c = vpl_contribution(v, m.p.xyz, m.n.xyz, m.wv.xyz, m.kd.rgb, m.f0.rgb, m.n.w, dmin, ndf_r);
  r.o[3] = vec4(surface_f_cos(m.n.xyz, -w, m.wv.xyz, m.kd.rgb, m.f0.rgb, m.n.w, ndf_r), c.d2);
  r.o[4] = vec4(c.c, c.ibar);
  bool ok;
  r.o[5] = vec4(rr_estimate(c, xi, delta, false, ok), float(ok));
  r.o[6] = vec4(blinn_phong_d_sin2(sin2, alpha), blinn_phong_f_cos_sin2(cos_a, cos_b, sin2, alpha), log_one_minus(sin2),
                microfacet_f_cos(SLC_NDF_BLINN_PHONG, cos_a, cos_b, cos_h, alpha));
  outputs[i] = r;
}
