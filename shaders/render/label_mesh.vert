#version 460
// engine/render: projects a labelled mesh's vertices with a pinhole camera.
// The clip transform puts pixel (u, v)'s centre, u = fx * x / z + cx on
// integers, at framebuffer coordinate u + 0.5, where Vulkan samples; clip w
// is camera z, so the fragment stage interpolates perspective-correctly. Clip
// z is reversed (1 at the near plane, 0 at the far plane) for an even
// relative precision of the float depth buffer over the whole range.

layout(location = 0) in vec3 position;     // world frame, metres
layout(location = 1) in vec4 color;        // RGBA8 unorm, alpha 1
layout(location = 2) in uvec2 label_instance;

// Host mirror: CameraPush in engine/render/mesh_renderer.cpp.
layout(push_constant) uniform Camera {
  vec4 world_to_camera[3];  // rows of [R | t]
  // clip x = projection.x * x + projection.y * z, clip y likewise with .z, .w
  vec4 projection;
  // clip z = depth_map.x - depth_map.y * z: near * far / (far - near) and near / (far - near)
  vec4 depth_map;
} camera;

layout(location = 0) out float camera_z;
layout(location = 1) out vec4 vertex_color;
layout(location = 2) flat out uvec2 vertex_ids;

void main() {
  vec4 p = vec4(position, 1.0);
  vec3 c = vec3(dot(camera.world_to_camera[0], p), dot(camera.world_to_camera[1], p),
                dot(camera.world_to_camera[2], p));
  gl_Position = vec4(camera.projection.x * c.x + camera.projection.y * c.z,
                     camera.projection.z * c.y + camera.projection.w * c.z,
                     camera.depth_map.x - camera.depth_map.y * c.z, c.z);
  camera_z = c.z;
  vertex_color = color;
  vertex_ids = label_instance;
}
