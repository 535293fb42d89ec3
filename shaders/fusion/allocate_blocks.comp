#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Allocation: every valid depth pixel walks the blocks its ray crosses within
// the truncation band (3-D DDA over the block grid) and inserts each into the
// hash table. New entries go on the pending list (slots come in the next
// submission, once the host has made room); every entry this frame touches is
// stamped and listed once, and that list is what integration visits.

#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"
#define FRAME_BINDING 2
#define DEPTH_BINDING 3
#include "common/frame.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, set = 0, binding = 4) writeonly buffer Pending { uint pending[]; };
layout(std430, set = 0, binding = 5) writeonly buffer Touched { uint touched[]; };

// The band spans at most 2 * 16 voxels = 4 blocks; a DDA over a segment of
// length L blocks visits at most 3 * (L + 1) cells.
const uint MAX_CELLS_PER_RAY = 32u;

void touch_block(ivec3 c) {
  if (!block_coord_in_range(c)) {
    atomicAdd(counters.out_of_range, 1u);
    return;
  }
  bool inserted;
  int e = hash_insert(c, frame.table_capacity, inserted);
  if (e < 0) {
    atomicAdd(counters.probe_overflows, 1u);
    return;
  }
  if (inserted) {
    uint n = atomicAdd(counters.new_count, 1u);
    pending[n] = uint(e);
  }
  // The plain read skips the atomic for the many rays that share a block.
  if (hash_entries[e].stamp != frame.pass_id &&
      atomicExchange(hash_entries[e].stamp, frame.pass_id) != frame.pass_id) {
    uint t = atomicAdd(counters.touched_count, 1u);
    touched[t] = uint(e);
  }
}

void main() {
  uvec2 pixel = gl_GlobalInvocationID.xy;
  if (pixel.x >= frame.width || pixel.y >= frame.height) return;
  float d = depth_at(pixel.x, pixel.y);
  if (d < frame.depth_min || d > frame.depth_max) return;

  // The pixel's ray at unit depth; the band is depth d - trunc .. d + trunc.
  precise float rx = (float(pixel.x) - frame.cx) / frame.fx;
  precise float ry = (float(pixel.y) - frame.cy) / frame.fy;
  precise float z0 = max(d - frame.truncation, 1e-3);
  precise float z1 = d + frame.truncation;
  vec3 a = transform_point(frame.camera_to_world, vec3(rx * z0, ry * z0, z0));
  vec3 b = transform_point(frame.camera_to_world, vec3(rx * z1, ry * z1, z1));
  precise vec3 ga = a * frame.inv_block_size;  // in block units
  precise vec3 gb = b * frame.inv_block_size;
  precise vec3 dir = gb - ga;

  ivec3 cell = ivec3(floor(ga));
  ivec3 last = ivec3(floor(gb));
  ivec3 step_dir = ivec3(sign(dir));
  // Parameter t in [0, 1] along the segment where the ray leaves the cell on
  // each axis, and how much t grows per cell.
  precise vec3 t_max;
  precise vec3 t_delta;
  for (int k = 0; k < 3; ++k) {
    if (dir[k] > 0.0) {
      t_max[k] = (floor(ga[k]) + 1.0 - ga[k]) / dir[k];
      t_delta[k] = 1.0 / dir[k];
    } else if (dir[k] < 0.0) {
      t_max[k] = (ga[k] - floor(ga[k])) / -dir[k];
      t_delta[k] = 1.0 / -dir[k];
    } else {
      t_max[k] = 2.0;
      t_delta[k] = 2.0;
    }
  }
  for (uint i = 0u; i < MAX_CELLS_PER_RAY; ++i) {
    touch_block(cell);
    if (cell == last) return;
    int axis = (t_max.x <= t_max.y && t_max.x <= t_max.z) ? 0 : (t_max.y <= t_max.z ? 1 : 2);
    if (t_max[axis] > 1.0) return;
    cell[axis] += step_dir[axis];
    t_max[axis] += t_delta[axis];
  }
  atomicAdd(counters.ray_overflows, 1u);
}
