#version 460
// engine/render: writes one surface sample per pixel into four attachments:
// camera z (perspective-correct, metres), the interpolated vertex colour, and
// the label and instance of the triangle's provoking vertex (Vulkan's
// default, the first vertex of each triangle in the index list).

layout(location = 0) in float camera_z;
layout(location = 1) in vec4 vertex_color;
layout(location = 2) flat in uvec2 vertex_ids;

layout(location = 0) out float out_depth;     // R32_SFLOAT
layout(location = 1) out vec4 out_color;      // R8G8B8A8_UNORM
layout(location = 2) out uint out_label;      // R16_UINT
layout(location = 3) out uint out_instance;   // R16_UINT

void main() {
  out_depth = camera_z;
  out_color = vertex_color;
  out_label = vertex_ids.x;
  out_instance = vertex_ids.y;
}
