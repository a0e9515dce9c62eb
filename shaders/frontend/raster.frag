#version 460
#extension GL_GOOGLE_include_directive : require
layout(push_constant) uniform Push {
  mat4 view_proj;
  vec4 eye;
  vec4 forward;
} pc;
layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 normal;
layout(location = 2) flat in float material;
layout(location = 0) out vec4 out_pos;     // xyz world position, w view depth or light distance (0: empty)
layout(location = 1) out vec4 out_normal;  // xyz unit normal, w material index

void main() {
  vec3 d = world_pos - pc.eye.xyz;
  out_pos = vec4(world_pos, pc.eye.w > 0.5 ? length(d) : dot(d, pc.forward.xyz));
  out_normal = vec4(normalize(normal), material);
}
