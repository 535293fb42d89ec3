// One RGB-D frame as the fusion passes see it (engine/fusion/frame_params.h
// mirrors FrameParams). Depth is uint16 in sensor units, two per word; colour
// is RGBA8 at depth resolution. Before including, define FRAME_BINDING and
// DEPTH_BINDING, and COLOR_BINDING when the pass reads colour.

#ifndef FRAME_GLSL
#define FRAME_GLSL

struct FrameParams {
  vec4 world_to_camera[3];  // rows of the 3x4 [R | t]
  vec4 camera_to_world[3];
  float fx, fy, cx, cy;
  uint width, height;
  float depth_unit;         // metres per depth unit (1 / depth shift)
  float depth_min, depth_max;
  float voxel_size;
  float truncation;         // metres
  float inv_block_size;     // 1 / (8 * voxel_size)
  float max_weight;
  uint pass_id;             // stamps the entries this frame touches
  uint has_color;
  uint table_capacity;
  float inv_fx, inv_fy;     // reciprocals, so passes multiply instead of divide
  float inv_truncation;
  uint gc_epoch;            // the garbage collector's current epoch
};

layout(std430, set = 0, binding = FRAME_BINDING) restrict readonly buffer FrameBlock { FrameParams frame; };
layout(std430, set = 0, binding = DEPTH_BINDING) restrict readonly buffer DepthImage { uint depth_words[]; };
#ifdef COLOR_BINDING
layout(std430, set = 0, binding = COLOR_BINDING) readonly buffer ColorImage { uint color_rgba[]; };
#endif

// Depth in metres at pixel (u, v); 0 where the sensor gave none.
float depth_at(uint u, uint v) {
  uint i = v * frame.width + u;
  uint word = depth_words[i >> 1];
  uint raw = (i & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16);
  precise float d = float(raw) * frame.depth_unit;
  return d;
}

// p transformed by the 3x4 rows m, summed left to right as the CPU reference
// does (precise: no fused multiply-add, no reassociation).
vec3 transform_point(vec4 m[3], vec3 p) {
  precise float x = m[0].x * p.x + m[0].y * p.y + m[0].z * p.z + m[0].w;
  precise float y = m[1].x * p.x + m[1].y * p.y + m[1].z * p.z + m[1].w;
  precise float z = m[2].x * p.x + m[2].y * p.y + m[2].z * p.z + m[2].w;
  return vec3(x, y, z);
}

#endif  // FRAME_GLSL
