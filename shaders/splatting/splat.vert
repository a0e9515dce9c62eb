#version 460
#extension GL_GOOGLE_include_directive : require
// Splatting [Dachsbacher06]: the proxy mesh (circumscribing the unit sphere) becomes VPL j's
// bounding sphere or ellipsoid, projected into the sub-image of j's interleave subset.
#include "common.glsl"
layout(push_constant) uniform Push { uint subset; } pc;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 4) readonly buffer Bounds { VplBounds bounds[]; };
layout(binding = 6) readonly buffer Counts { uint counts[]; };

layout(location = 0) in vec4 in_pos;  // proxy vertex, w 1
layout(location = 0) flat out uint vpl;

// The viewport is sub-image (bx, by) of sub_w x sub_h pixels. Screen pixel X = u N + bx has its
// centre at x_ndc = 2 (X + 1/2) / W - 1 and must land on the centre u + 1/2 of sub-image pixel u:
// x_sub = (X - bx - 1/2) / N + 1/2 = (x_ndc' + 1) sub_w / 2 gives x_ndc' = s x_ndc + t with
// s = W / (N sub_w), t = s - 1 + (N - 2 bx - 1) / (N sub_w); the same in y. Returns (s, t) per axis.
vec4 subset_clip_map(uvec2 b, uvec4 screen, uvec4 shading) {
  float n = float(screen.z);
  vec2 sub = vec2(shading.zw);
  vec2 s = vec2(screen.xy) / (n * sub);
  vec2 t = s - 1.0 + (n - 2.0 * vec2(b) - 1.0) / (n * sub);
  return vec4(s.x, t.x, s.y, t.y);
}

// Rasterization covers the pixels whose centres lie inside the projected proxy, but a rasterizer
// first snaps vertices to its sub-pixel grid (Vulkan allows 4 bits, 1/16 pixel: SwiftShader has 4,
// lavapipe 8), which moves a needle's edges past centres inside it. So the volume grows by a world
// distance eps of DILATION sub-image pixels at its farthest view depth: a ball of radius eps at view
// depth z projects onto a disc of radius eps / z on the image plane (displacements across the view
// axis), so the grown volume's projection holds the volume's grown by DILATION pixels, and the
// proxy of the semi-axes grown by eps holds the grown volume (its Minkowski sum with the ball).
const float DILATION = 0.25;

float dilation(VplBounds b) {
  float farthest = -(frame.view * vec4(b.sphere.xyz, 1.0)).z + abs(b.sphere.w);
  vec2 pixel = 2.0 * frame.proj.xy / vec2(frame.shading.zw);  // a sub-image pixel at view depth 1
  return DILATION * max(farthest, frame.proj.z) * max(pixel.x, pixel.y);
}

void main() {
  uint n = frame.screen.z;
  vpl = counts[SLC_COUNT_SUBSETS + pc.subset] + uint(gl_InstanceIndex);  // the draw has the subset's count
  VplBounds b = bounds[vpl];
  if (!(b.sphere.w > 0.0)) {  // the VPL reaches nothing: outside the clip volume, no fragments
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
    return;
  }
  vec3 world;
  float eps = dilation(b);
  if (b.axis.w > 0.0) {
    vec3 t1 = normalize(b.m1.xyz), t2 = normalize(b.m2.xyz);  // the minor axes, b's and c's
    world = b.sphere.xyz + b.axis.xyz * ((b.shape.x + eps) * in_pos.x) + t1 * ((b.shape.y + eps) * in_pos.y) +
            t2 * ((b.shape.z + eps) * in_pos.z);
  } else {
    world = b.sphere.xyz + (b.sphere.w + eps) * in_pos.xyz;
  }
  vec4 clip = frame.view_proj * vec4(world, 1.0);
  // w is the view depth. The back face that covers a pixel lies beyond its G-buffer point, so
  // beyond the near plane (kept: it bounds 1/w) and possibly beyond the far plane (moved to infinity).
  clip.z = clip.w - frame.proj.z;
  vec4 map = subset_clip_map(uvec2(pc.subset % n, pc.subset / n), frame.screen, frame.shading);
  clip.x = map.x * clip.x + map.y * clip.w;
  clip.y = map.z * clip.y + map.w * clip.w;
  gl_Position = clip;
}
