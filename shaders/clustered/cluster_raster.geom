#version 460
#extension GL_GOOGLE_include_directive : require
// Conservative rasterization without VK_EXT_conservative_rasterization in a geometry shader
// (cluster_dilate.glsl).
#include "cluster_common.glsl"
#include "cluster_dilate.glsl"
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

vec4 box;

void emit(vec2 w) {
  gl_Position = window_to_clip(w, pc.viewport);
  g_plane = v_plane[0];
  g_info = v_info[0];
  g_vpl = v_vpl[0];
  g_box = box;
  EmitVertex();
}

void main() {
  if (v_info[0].w == 0.0) return;
  vec2 strip[4];
  int count = dilated_polygon(vec4[3](gl_in[0].gl_Position, gl_in[1].gl_Position, gl_in[2].gl_Position),
                              pc.viewport, strip, box);
  if (count == 0) return;
  for (int i = 0; i < count; ++i) emit(strip[i]);
  EndPrimitive();
}
