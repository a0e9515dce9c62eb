#version 460
#extension GL_GOOGLE_include_directive : require
// Reorders the G-buffer into N x N sub-images (N = 1: a plain copy) so that every tile of a
// sub-image sees one VPL subset [Segovia06].
#include "common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1, rgba32f) uniform readonly image2D gbuf_pos;
layout(binding = 2, rgba32f) uniform readonly image2D gbuf_normal;
layout(binding = 3) writeonly buffer Samples { GSample samples[]; };

void main() {
  uvec2 sp = gl_GlobalInvocationID.xy;
  if (sp.x >= frame.shading.x || sp.y >= frame.shading.y) return;
  uint n = frame.screen.z;
  uvec2 xy = (sp % frame.shading.zw) * n + sp / frame.shading.zw;
  GSample g = GSample(vec4(0), vec4(0));
  if (xy.x < frame.screen.x && xy.y < frame.screen.y)
    g = GSample(imageLoad(gbuf_pos, ivec2(xy)), imageLoad(gbuf_normal, ivec2(xy)));
  samples[sp.y * frame.shading.x + sp.x] = g;
}
