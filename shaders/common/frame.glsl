// One RGB-D frame as the fusion passes see it (engine/fusion/fusion_types.h
// mirrors FrameParams), in one of two layouts: the depth rows (uint16 in
// sensor units, two per word, rows `depth_pitch` pixels apart, a multiple of
// 8, so a row's 8-pixel groups are aligned uvec4 words), which allocation
// reads 8 pixels at a time; and the pixel samples (depth and RGBA8 side by
// side, rows `width` apart, a texel buffer), which integration fetches a
// pixel at a time.
// Before including, define FRAME_BINDING, and DEPTH_BINDING or
// PIXEL_SAMPLES_BINDING for the layout the pass reads.

#ifndef FRAME_GLSL
#define FRAME_GLSL

struct FrameParams {
  vec4 world_to_camera[3];  // rows of the 3x4 [R | t]
  vec4 camera_to_world[3];
  float fx, fy, cx, cy;
  uint width, height;
  uint depth_pitch;         // pixels from one depth row to the next
  float depth_unit;         // metres per depth unit (1 / depth shift)
  float depth_min, depth_max;
  float voxel_size;
  float truncation;         // metres
  float inv_block_size;     // 1 / (8 * voxel_size)
  float max_weight;
  uint pass_id;             // stamps the entries this frame touches
  uint reserved;             // was has_color: integration is specialised on colour instead
  uint table_capacity;
  float inv_fx, inv_fy;     // reciprocals, so passes multiply instead of divide
  float inv_truncation;
  uint gc_epoch;            // the garbage collector's current epoch
  uint pad0, pad1, pad2;
};

// A uniform buffer: lavapipe reads it once for all lanes at a uniform
// offset, where a storage buffer is read lane by lane.
layout(std140, set = 0, binding = FRAME_BINDING) uniform FrameBlock { FrameParams frame; };
#ifdef DEPTH_BINDING
// Eight depth pixels per uvec4, two per word, low half first.
layout(std430, set = 0, binding = DEPTH_BINDING) readonly buffer DepthImage { uvec4 depth_quads[]; };
#endif
#ifdef PIXEL_SAMPLES_BINDING
// Depth and colour of each pixel side by side (x: raw depth, y: RGBA8 or 0),
// rows `width` pixels apart, as R32G32_UINT texels: integration fetches one
// pixel per voxel, and lavapipe fetches a texel faster than it gathers from
// a storage buffer (the room's integration 5.43 -> 4.86 ms a frame); one
// fetch brings both.
layout(set = 0, binding = PIXEL_SAMPLES_BINDING) uniform usamplerBuffer pixel_texels;
#endif

// p transformed by the 3x4 rows m, summed left to right as the CPU reference
// does (precise: no fused multiply-add, no reassociation).
vec3 transform_point(vec4 m[3], vec3 p) {
  precise float x = m[0].x * p.x + m[0].y * p.y + m[0].z * p.z + m[0].w;
  precise float y = m[1].x * p.x + m[1].y * p.y + m[1].z * p.z + m[1].w;
  precise float z = m[2].x * p.x + m[2].y * p.y + m[2].z * p.z + m[2].w;
  return vec3(x, y, z);
}

#endif  // FRAME_GLSL
