#version 460
#extension GL_GOOGLE_include_directive : require
// Back to screen layout, the N x N geometry-aware filter over the interleaved pattern
// (every N x N window holds each subset once), and the composite direct + indirect.
#include "common.glsl"
layout(local_size_x = SLC_GROUP_2D, local_size_y = SLC_GROUP_2D) in;

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Shading { vec4 shading[]; };
layout(binding = 3) readonly buffer Direct { vec4 direct[]; };
layout(binding = 4) writeonly buffer Indirect { vec4 indirect[]; };
layout(binding = 5) writeonly buffer Final { vec4 final_image[]; };

const float DEPTH_TOLERANCE = 0.05;  // relative view depth difference still on one surface
const float NORMAL_TOLERANCE = 0.9;  // cosine between normals still on one surface

void main() {
  uvec2 xy = gl_GlobalInvocationID.xy;
  uint w = frame.screen.x, h = frame.screen.y, n = frame.screen.z;
  if (xy.x >= w || xy.y >= h) return;
  uint pixel = xy.y * w + xy.x;
  uint centre = shading_index(xy, frame.shading, n);
  GSample g = samples[centre];
  vec3 sum = shading[centre].rgb;
  if (n > 1 && g.pos_depth.w > 0.0) {
    float count = 1.0;
    int lo = -int(n / 2);
    for (int dy = lo; dy < lo + int(n); ++dy)
      for (int dx = lo; dx < lo + int(n); ++dx) {
        ivec2 q = ivec2(xy) + ivec2(dx, dy);
        if ((dx == 0 && dy == 0) || q.x < 0 || q.y < 0 || q.x >= int(w) || q.y >= int(h)) continue;
        uint k = shading_index(uvec2(q), frame.shading, n);
        GSample o = samples[k];
        bool same = abs(o.pos_depth.w - g.pos_depth.w) < DEPTH_TOLERANCE * g.pos_depth.w &&
                    dot(o.normal_mat.xyz, g.normal_mat.xyz) > NORMAL_TOLERANCE;
        if (same) { sum += shading[k].rgb; count += 1.0; }
      }
    sum /= count;
  }
  float coverage = g.pos_depth.w > 0.0 ? 1.0 : 0.0;  // A: the pixel has geometry
  indirect[pixel] = vec4(sum, coverage);
  final_image[pixel] = vec4(direct[pixel].rgb + sum, coverage);
}
