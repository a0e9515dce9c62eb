#version 460
#extension GL_GOOGLE_include_directive : require
// Direct light of the spot, with the RSM's light distances as the shadow map.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1, rgba32f) uniform readonly image2D gbuf_pos;
layout(binding = 2, rgba32f) uniform readonly image2D gbuf_normal;
layout(binding = 3, rgba32f) uniform readonly image2D rsm_pos;
layout(binding = 4) readonly buffer Materials { Material materials[]; };
layout(binding = 5) writeonly buffer Direct { vec4 direct[]; };

// Shadow bias relative to the light distance (scale-free): a constant part, plus the depth
// change across one RSM texel of a surface tilted away from the light.
const float SHADOW_BIAS = 0.002;
const float SHADOW_SLOPE_BIAS = 1.5;

void main() {
  uvec2 xy = gl_GlobalInvocationID.xy;
  if (xy.x >= frame.screen.x || xy.y >= frame.screen.y) return;
  vec4 pos = imageLoad(gbuf_pos, ivec2(xy));
  vec4 nrm = imageLoad(gbuf_normal, ivec2(xy));
  vec3 result = vec3(0.0);
  if (pos.w > 0.0) {
    Surface s = make_surface(GSample(pos, nrm), materials[uint(nrm.w)], frame.eye.xyz);
    vec3 l = frame.light_pos.xyz - s.p;
    float dist = length(l);
    vec3 wl = l / dist;
    float falloff = spot_falloff(dot(-wl, frame.light_dir.xyz), frame.spot.x, frame.spot.y);
    vec3 intensity = frame.light_intensity.rgb * falloff;
    vec4 clip = frame.light_view_proj * vec4(s.p, 1.0);
    float visible = 0.0;
    if (clip.w > 0.0) {
      vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
      int n = int(frame.screen.w);
      ivec2 t = ivec2(floor(uv * float(n)));
      if (all(greaterThanEqual(t, ivec2(0))) && all(lessThan(t, ivec2(n)))) {
        float stored = imageLoad(rsm_pos, t).w;
        float cos_l = max(dot(s.n, wl), 0.1);
        float texel_angle = 2.0 * frame.light_pos.w / float(n);
        float bias = SHADOW_BIAS + SHADOW_SLOPE_BIAS * texel_angle * sqrt(1.0 - cos_l * cos_l) / cos_l;
        visible = (stored <= 0.0 || dist <= stored * (1.0 + bias)) ? 1.0 : 0.0;
      }
    }
    float d2 = max(dist * dist, frame.culling.y * frame.culling.y);
    result = surface_f_cos(s.n, wl, s.wv, s.kd, s.f0, s.alpha, s.ndf) * intensity * (visible / d2);
  }
  direct[xy.y * frame.screen.x + xy.x] = vec4(result, 1.0);
}
