#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Allocation: every valid depth pixel walks the blocks its ray crosses within
// the truncation band (3-D DDA over the block grid) and inserts each into the
// hash table. New entries go on the pending list (plan_assign hands them
// slots next); every entry this frame touches is stamped and listed once, and
// that list is what integration visits.
//
// Each invocation walks a run of 16 pixels of one row, read as two 16-byte
// loads, gathers the distinct blocks the run crosses in registers, and
// touches them after the walk. Neighbouring pixels cross nearly the same
// blocks, so the hash table sees each block a few times per frame rather
// than once per pixel. The walk's loop holds no memory access: lavapipe runs
// a loop body, ifs and all, for every lane until the last lane is done, so
// hash probes inside it would run at every step of every ray.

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

// Pixels per invocation (engine/fusion/tsdf_integrator.cpp sizes the grid
// with the same number).
const uint RUN_LENGTH = 16u;
// The band spans at most 2 * 16 voxels = 4 blocks; a DDA over a segment of
// length L blocks visits at most 3 * (L + 1) cells.
const uint MAX_CELLS_PER_RAY = 32u;

// The distinct blocks a run crossed, in plain locals (not an array, which
// lavapipe would keep in memory); `count` may pass 8: the extra blocks then
// are not held, and the run is walked again with direct touches.
struct Gathered {
  ivec3 b0, b1, b2, b3, b4, b5, b6, b7;
  uint count;
};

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
  // The plain read skips the atomic for blocks other invocations listed.
  uint pass_id = frame.pass_id;
  if (hash_entries[e].stamp != pass_id && atomicExchange(hash_entries[e].stamp, pass_id) != pass_id) {
    uint t = atomicAdd(counters.touched_count, 1u);
    touched[t] = uint(e);
  }
}

void gather_block(ivec3 c, inout Gathered g) {
  bool seen = (g.count > 0u && c == g.b0) || (g.count > 1u && c == g.b1) || (g.count > 2u && c == g.b2) ||
              (g.count > 3u && c == g.b3) || (g.count > 4u && c == g.b4) || (g.count > 5u && c == g.b5) ||
              (g.count > 6u && c == g.b6) || (g.count > 7u && c == g.b7);
  if (seen) return;
  // Slot `count` takes the block; selects, not indexing, keep it in registers.
  g.b0 = g.count == 0u ? c : g.b0;
  g.b1 = g.count == 1u ? c : g.b1;
  g.b2 = g.count == 2u ? c : g.b2;
  g.b3 = g.count == 3u ? c : g.b3;
  g.b4 = g.count == 4u ? c : g.b4;
  g.b5 = g.count == 5u ? c : g.b5;
  g.b6 = g.count == 6u ? c : g.b6;
  g.b7 = g.count == 7u ? c : g.b7;
  g.count += 1u;
}

// Walks the blocks of pixel (u, v)'s band; each goes to gather_block, or,
// with `direct`, straight to touch_block.
void walk_pixel(uint u, uint v, uint raw, inout Gathered gathered, bool direct) {
  precise float d = float(raw) * frame.depth_unit;
  if (d < frame.depth_min || d > frame.depth_max) return;

  // The pixel's ray at unit depth; the band is depth d - trunc .. d + trunc.
  precise float rx = (float(u) - frame.cx) * frame.inv_fx;
  precise float ry = (float(v) - frame.cy) * frame.inv_fy;
  precise float z0 = max(d - frame.truncation, 1e-3);
  precise float z1 = d + frame.truncation;
  vec3 a = transform_point(frame.camera_to_world, vec3(rx * z0, ry * z0, z0));
  vec3 b = transform_point(frame.camera_to_world, vec3(rx * z1, ry * z1, z1));
  precise vec3 ga = a * frame.inv_block_size;  // in block units
  precise vec3 gb = b * frame.inv_block_size;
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
    if (direct) {
      touch_block(cell);
    } else {
      gather_block(cell, gathered);
    }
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
  uint width = frame.width;
  uint runs_per_row = (width + RUN_LENGTH - 1u) / RUN_LENGTH;
  uint run = flat_invocation_index();
  uint v = run / runs_per_row;
  if (v >= frame.height) return;
  uint u0 = (run % runs_per_row) * RUN_LENGTH;
  // Rows are padded to a multiple of 8 pixels, so a run is 1 or 2 quads.
  uint q = (v * frame.depth_pitch + u0) >> 3;
  uvec4 first = depth_quads[q];
  uvec4 second = u0 + 8u < width ? depth_quads[q + 1u] : uvec4(0u);

  Gathered gathered;
  gathered.count = 0u;
  uint run_end = min(RUN_LENGTH, width - u0);
  for (uint k = 0u; k < run_end; ++k) {
    uint word = (k < 8u ? first : second)[(k >> 1) & 3u];
    walk_pixel(u0 + k, v, (k & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16), gathered, false);
  }
  // All lanes touch their k-th block together.
  if (gathered.count > 0u) touch_block(gathered.b0);
  if (gathered.count > 1u) touch_block(gathered.b1);
  if (gathered.count > 2u) touch_block(gathered.b2);
  if (gathered.count > 3u) touch_block(gathered.b3);
  if (gathered.count > 4u) touch_block(gathered.b4);
  if (gathered.count > 5u) touch_block(gathered.b5);
  if (gathered.count > 6u) touch_block(gathered.b6);
  if (gathered.count > 7u) touch_block(gathered.b7);
  // A run that crossed more than 8 blocks (steep, far surfaces) is walked
  // again with direct touches; touching a block twice changes nothing.
  if (gathered.count > 8u) {
    for (uint k = 0u; k < run_end; ++k) {
      uint word = (k < 8u ? first : second)[(k >> 1) & 3u];
      walk_pixel(u0 + k, v, (k & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16), gathered, true);
    }
  }
}
