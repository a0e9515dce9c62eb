#version 460
#extension GL_GOOGLE_include_directive : require
// Conservative rasterization without VK_EXT_conservative_rasterization [Hasselgren05]: the
// triangle, clipped by the near plane, is dilated so that every tile pixel it touches has its
// centre inside; the fragment shader cuts the spikes of acute corners with the polygon's
// bounding box grown by half a pixel.
#include "cluster_common.glsl"
layout(triangles) in;
layout(triangle_strip, max_vertices = 4) out;

layout(push_constant) uniform Push { ClusterPush pc; };
layout(location = 0) flat in vec4 v_plane[];
layout(location = 1) flat in vec4 v_info[];
layout(location = 2) flat in uint v_vpl[];
layout(location = 0) flat out vec4 g_plane;
layout(location = 1) flat out vec4 g_info;
layout(location = 2) flat out uint g_vpl;
layout(location = 3) flat out vec4 g_box;  // window-space bounding box, grown by HALF_PIXEL

// Half a pixel plus 1/64: slack for the float error of the window coordinates.
const float HALF_PIXEL = 0.5 + 1.0 / 64.0;

vec4 box;

void emit(vec2 w) {
  gl_Position = vec4((w - pc.viewport.xy) / pc.viewport.zw * 2.0 - 1.0, 0.5, 1.0);
  g_plane = v_plane[0];
  g_info = v_info[0];
  g_vpl = v_vpl[0];
  g_box = box;
  EmitVertex();
}

float cross2(vec2 a, vec2 b) { return a.x * b.y - a.y * b.x; }

void main() {
  if (v_info[0].w == 0.0) return;
  // Sutherland-Hodgman against clip z >= 0 (view depth >= near): 0, 3 or 4 vertices.
  vec4 clip[4];
  int count = 0;
  for (int i = 0; i < 3; ++i) {
    vec4 a = gl_in[i].gl_Position, b = gl_in[(i + 1) % 3].gl_Position;
    if (a.z >= 0.0) clip[count++] = a;
    if ((a.z >= 0.0) != (b.z >= 0.0)) clip[count++] = mix(a, b, a.z / (a.z - b.z));
  }
  if (count < 3) return;
  vec2 win[4];
  vec2 lo = vec2(1e30), hi = vec2(-1e30);
  float area2 = 0.0;
  for (int i = 0; i < count; ++i) {
    win[i] = pc.viewport.xy + (clip[i].xy / clip[i].w * 0.5 + 0.5) * pc.viewport.zw;
    lo = min(lo, win[i]);
    hi = max(hi, win[i]);
  }
  for (int i = 0; i < count; ++i) area2 += cross2(win[i], win[(i + 1) % count]);
  box = vec4(lo - HALF_PIXEL, hi + HALF_PIXEL);

  // Outward unit edge normals; a degenerate polygon (zero area, a vanishing edge, an edge that
  // turns back) falls back to its grown bounding box, which is conservative on its own.
  vec2 normal[4];
  bool degenerate = !(abs(area2) > 1e-6);
  for (int i = 0; i < count && !degenerate; ++i) {
    vec2 e = win[(i + 1) % count] - win[i];
    float len = length(e);
    degenerate = !(len > 1e-4);
    normal[i] = sign(area2) * vec2(e.y, -e.x) / len;
  }
  vec2 dilated[4];
  for (int i = 0; i < count && !degenerate; ++i) {
    // Vertex i moves along the bisector of its edges' normals until it lies on or beyond both
    // edges pushed out by the pixel's half extent along their normal (HALF_PIXEL (|nx| + |ny|)).
    vec2 na = normal[(i + count - 1) % count], nb = normal[i];
    vec2 m = na + nb;
    float m2 = dot(m, m);  // 2 (1 + na.nb)
    degenerate = !(m2 > 1e-6);
    float push = HALF_PIXEL * max(abs(na.x) + abs(na.y), abs(nb.x) + abs(nb.y));
    dilated[i] = win[i] + m * (2.0 * push / m2);
  }
  if (degenerate) {
    emit(box.xy); emit(box.zy); emit(box.xw); emit(box.zw);
  } else if (count == 3) {
    emit(dilated[0]); emit(dilated[1]); emit(dilated[2]);
  } else {
    emit(dilated[0]); emit(dilated[1]); emit(dilated[3]); emit(dilated[2]);
  }
  EndPrimitive();
}
