#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Allocation: every valid depth pixel walks the blocks its ray crosses within
// the truncation band (3-D DDA over the block grid) and inserts each into the
// hash table. New entries go on the pending list (plan_assign hands them
// slots next); every entry this frame touches is stamped and listed once, and
// that list is what integration visits.
//
// Neighbouring pixels cross nearly the same blocks, so each invocation walks
// a run of pixels along a row and skips the blocks it touched last: the hash
// table sees each block a few times per frame rather than once per pixel,
// and lavapipe, whose cost is per invocation, runs far fewer of them.

#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"
#define FRAME_BINDING 2
#define DEPTH_BINDING 3
#include "common/frame.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 4) writeonly buffer Pending { uint pending[]; };
layout(std430, set = 0, binding = 5) writeonly buffer Touched { uint touched[]; };

// Pixels per invocation, along a row (engine/fusion/tsdf_integrator.cpp sizes
// the grid with the same number).
const uint RUN_LENGTH = 16u;
// The band spans at most 2 * 16 voxels = 4 blocks; a DDA over a segment of
// length L blocks visits at most 3 * (L + 1) cells.
const uint MAX_CELLS_PER_RAY = 32u;
// The last blocks an invocation touched, newest first: plain locals, not an
// array, so they live in registers.
struct Recent {
  ivec3 b0, b1, b2, b3;
};

void touch_block(ivec3 c, uint table_capacity, uint pass_id) {
  if (!block_coord_in_range(c)) {
    atomicAdd(counters.out_of_range, 1u);
    return;
  }
  bool inserted;
  int e = hash_insert(c, table_capacity, inserted);
  if (e < 0) {
    atomicAdd(counters.probe_overflows, 1u);
    return;
  }
  if (inserted) {
    uint n = atomicAdd(counters.new_count, 1u);
    pending[n] = uint(e);
  }
  // The plain read skips the atomic for blocks other invocations listed.
  if (hash_entries[e].stamp != pass_id && atomicExchange(hash_entries[e].stamp, pass_id) != pass_id) {
    uint t = atomicAdd(counters.touched_count, 1u);
    touched[t] = uint(e);
  }
}

// Touches `c` unless this invocation touched it lately.
void touch_block_once(ivec3 c, inout Recent recent, uint table_capacity, uint pass_id) {
  if (c == recent.b0 || c == recent.b1 || c == recent.b2 || c == recent.b3) return;
  touch_block(c, table_capacity, pass_id);
  recent.b3 = recent.b2;
  recent.b2 = recent.b1;
  recent.b1 = recent.b0;
  recent.b0 = c;
}

// The frame constants this pass needs, read once per invocation: lavapipe
// would otherwise reload them from memory for every pixel.
struct Camera {
  vec4 c2w[3];
  float cx, cy, inv_fx, inv_fy;
  float depth_unit, depth_min, depth_max, truncation, inv_block_size;
  uint width, table_capacity, pass_id;
};

void walk_pixel(Camera cam, uint u, uint v, uint raw, inout Recent recent) {
  precise float d = float(raw) * cam.depth_unit;
  if (d < cam.depth_min || d > cam.depth_max) return;

  // The pixel's ray at unit depth; the band is depth d - trunc .. d + trunc.
  precise float rx = (float(u) - cam.cx) * cam.inv_fx;
  precise float ry = (float(v) - cam.cy) * cam.inv_fy;
  precise float z0 = max(d - cam.truncation, 1e-3);
  precise float z1 = d + cam.truncation;
  vec3 a = transform_point(cam.c2w, vec3(rx * z0, ry * z0, z0));
  vec3 b = transform_point(cam.c2w, vec3(rx * z1, ry * z1, z1));
  precise vec3 ga = a * cam.inv_block_size;  // in block units
  precise vec3 gb = b * cam.inv_block_size;
  precise vec3 dir = gb - ga;

  ivec3 cell = ivec3(floor(ga));
  ivec3 last = ivec3(floor(gb));
  // Along the segment (t in 0..1): where it leaves the current cell on each
  // axis, and how far t goes per cell.
  precise vec3 t_delta = vec3(2.0);
  precise vec3 t_max = vec3(2.0);
  ivec3 step_dir = ivec3(0);
  if (dir.x != 0.0) {
    t_delta.x = 1.0 / abs(dir.x);
    t_max.x = (dir.x > 0.0 ? floor(ga.x) + 1.0 - ga.x : ga.x - floor(ga.x)) * t_delta.x;
    step_dir.x = dir.x > 0.0 ? 1 : -1;
  }
  if (dir.y != 0.0) {
    t_delta.y = 1.0 / abs(dir.y);
    t_max.y = (dir.y > 0.0 ? floor(ga.y) + 1.0 - ga.y : ga.y - floor(ga.y)) * t_delta.y;
    step_dir.y = dir.y > 0.0 ? 1 : -1;
  }
  if (dir.z != 0.0) {
    t_delta.z = 1.0 / abs(dir.z);
    t_max.z = (dir.z > 0.0 ? floor(ga.z) + 1.0 - ga.z : ga.z - floor(ga.z)) * t_delta.z;
    step_dir.z = dir.z > 0.0 ? 1 : -1;
  }
  for (uint i = 0u; i < MAX_CELLS_PER_RAY; ++i) {
    touch_block_once(cell, recent, cam.table_capacity, cam.pass_id);
    if (cell == last) return;
    // Step across the nearest cell boundary (ties: x, then y, then z).
    if (t_max.x <= t_max.y && t_max.x <= t_max.z) {
      if (t_max.x > 1.0) return;
      cell.x += step_dir.x;
      t_max.x += t_delta.x;
    } else if (t_max.y <= t_max.z) {
      if (t_max.y > 1.0) return;
      cell.y += step_dir.y;
      t_max.y += t_delta.y;
    } else {
      if (t_max.z > 1.0) return;
      cell.z += step_dir.z;
      t_max.z += t_delta.z;
    }
  }
  atomicAdd(counters.ray_overflows, 1u);
}

void main() {
  Camera cam;
  cam.c2w = frame.camera_to_world;
  cam.cx = frame.cx;
  cam.cy = frame.cy;
  cam.inv_fx = frame.inv_fx;
  cam.inv_fy = frame.inv_fy;
  cam.depth_unit = frame.depth_unit;
  cam.depth_min = frame.depth_min;
  cam.depth_max = frame.depth_max;
  cam.truncation = frame.truncation;
  cam.inv_block_size = frame.inv_block_size;
  cam.width = frame.width;
  cam.table_capacity = frame.table_capacity;
  cam.pass_id = frame.pass_id;
  uint height = frame.height;

  // Runs are RUN_LENGTH pixels of one row; the width is a multiple of 2, so
  // a run starts on a word boundary of the packed depth image.
  uint runs_per_row = (cam.width + RUN_LENGTH - 1u) / RUN_LENGTH;
  uint run = flat_invocation_index();
  uint v = run / runs_per_row;
  if (v >= height) return;
  uint u0 = (run % runs_per_row) * RUN_LENGTH;
  uint u1 = min(u0 + RUN_LENGTH, cam.width);
  // No block has this coordinate: nothing matches before the first touch.
  const ivec3 none = ivec3(-BLOCK_COORD_LIMIT - 1);
  Recent recent = Recent(none, none, none, none);
  for (uint u = u0; u < u1; ++u) {
    uint i = v * cam.width + u;
    uint word = depth_words[i >> 1];
    walk_pixel(cam, u, v, (i & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16), recent);
  }
}
