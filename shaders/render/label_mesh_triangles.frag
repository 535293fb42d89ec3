#version 460
// engine/render, with triangle ids: label_mesh.frag's four attachments plus
// the index of the triangle in the draw's triangle list, plus 1 (0 is the
// clear value, no surface). gl_PrimitiveID in a fragment shader needs the
// Geometry capability, so this variant is only built on devices with the
// geometryShader feature (DeviceLimits::fragment_primitive_id).

layout(location = 0) in float camera_z;
layout(location = 1) in vec4 vertex_color;
layout(location = 2) flat in uvec2 vertex_ids;

layout(location = 0) out float out_depth;     // R32_SFLOAT
layout(location = 1) out vec4 out_color;      // R8G8B8A8_UNORM
layout(location = 2) out uint out_label;      // R16_UINT
layout(location = 3) out uint out_instance;   // R16_UINT
layout(location = 4) out uint out_triangle;   // R32_UINT

void main() {
  out_depth = camera_z;
  out_color = vertex_color;
  out_label = vertex_ids.x;
  out_instance = vertex_ids.y;
  out_triangle = uint(gl_PrimitiveID) + 1u;
}
