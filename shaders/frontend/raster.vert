#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer and RSM: world position, normal and material of the nearest surface.
layout(push_constant) uniform Push {
  mat4 view_proj;
  vec4 eye;      // xyz viewpoint, w 1 for the light (store distance), 0 for the camera (view depth)
  vec4 forward;  // xyz camera axis
} pc;
layout(location = 0) in vec4 in_pos;     // xyz, w material index
layout(location = 1) in vec4 in_normal;
layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 normal;
layout(location = 2) flat out float material;

void main() {
  world_pos = in_pos.xyz;
  normal = in_normal.xyz;
  material = in_pos.w;
  gl_Position = pc.view_proj * vec4(in_pos.xyz, 1.0);
}
