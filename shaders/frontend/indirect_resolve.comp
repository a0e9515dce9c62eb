#version 460
#extension GL_GOOGLE_include_directive : require
// Back to screen layout, the N x N geometry-aware filter over the interleaved pattern
// (every N x N window holds each subset once), and the composite direct + indirect.
// A group first gathers its SIDE x SIDE pixels and their window's apron, (SIDE + N - 1)^2 texels
// of depth, normal and indirect light, into shared memory: each texel is fetched (and its
// shading-layout index computed) once per group instead of once per window that holds it. The
// taps, their order and the sums are the per-pixel filter's, so the image is the same bit for bit.
#include "common.glsl"
layout(local_size_x_id = 0, local_size_y_id = 0) in;
layout(constant_id = 0) const uint SIDE = 8;
layout(constant_id = 1) const uint N = 1;  // interleave

layout(binding = 0) readonly buffer FrameBuf { FrameData frame; };
layout(binding = 1) readonly buffer Samples { GSample samples[]; };
layout(binding = 2) readonly buffer Shading { vec4 shading[]; };
layout(binding = 3) readonly buffer Direct { vec4 direct[]; };
layout(binding = 4) writeonly buffer Indirect { vec4 indirect[]; };
layout(binding = 5) writeonly buffer Final { vec4 final_image[]; };

const float DEPTH_TOLERANCE = 0.05;  // relative view depth difference still on one surface
const float NORMAL_TOLERANCE = 0.9;  // cosine between normals still on one surface
const int LO = -int(N / 2);          // the window spans LO .. LO + N - 1 around its pixel
const uint APRON = SIDE + N - 1;
const float OUTSIDE = 1.0 / 0.0;     // depth of a texel beyond the image: no surface matches it

shared float tile_depth[APRON * APRON];
shared vec3 tile_normal[APRON * APRON];
shared vec3 tile_light[APRON * APRON];

void main() {
  uint w = frame.screen.x, h = frame.screen.y;
  ivec2 corner = ivec2(gl_WorkGroupID.xy * SIDE) + LO;
  for (uint i = gl_LocalInvocationIndex; i < APRON * APRON; i += SIDE * SIDE) {
    ivec2 q = corner + ivec2(i % APRON, i / APRON);
    bool inside = q.x >= 0 && q.y >= 0 && q.x < int(w) && q.y < int(h);
    uint k = inside ? shading_index(uvec2(q), frame.shading, N) : 0u;
    tile_depth[i] = inside ? samples[k].pos_depth.w : OUTSIDE;
    tile_normal[i] = inside ? samples[k].normal_mat.xyz : vec3(0.0);
    tile_light[i] = inside ? shading[k].rgb : vec3(0.0);
  }
  barrier();

  uvec2 xy = gl_GlobalInvocationID.xy;
  if (xy.x >= w || xy.y >= h) return;
  uint pixel = xy.y * w + xy.x;
  uint centre = (gl_LocalInvocationID.y - LO) * APRON + gl_LocalInvocationID.x - LO;
  float depth = tile_depth[centre];
  vec3 normal = tile_normal[centre];
  vec3 sum = tile_light[centre];
  if (N > 1 && depth > 0.0) {
    float count = 1.0;
    for (int dy = 0; dy < int(N); ++dy)
      for (int dx = 0; dx < int(N); ++dx) {
        if (dx == -LO && dy == -LO) continue;
        uint k = (gl_LocalInvocationID.y + dy) * APRON + gl_LocalInvocationID.x + dx;
        bool same = abs(tile_depth[k] - depth) < DEPTH_TOLERANCE * depth &&
                    dot(tile_normal[k], normal) > NORMAL_TOLERANCE;
        if (same) { sum += tile_light[k]; count += 1.0; }
      }
    sum /= count;
  }
  float coverage = depth > 0.0 ? 1.0 : 0.0;  // A: the pixel has geometry
  indirect[pixel] = vec4(sum, coverage);
  final_image[pixel] = vec4(direct[pixel].rgb + sum, coverage);
}
