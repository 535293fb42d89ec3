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
// loads, gathers the distinct blocks the run crosses as bits in registers,
// and touches them after the walk. Neighbouring pixels cross nearly the same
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

// The distinct blocks a run crossed, as bits of a 4x4x4 box of blocks around
// the first band it met: setting a bit is a few register operations, where
// comparing against a list of blocks costs one compare per entry at every
// step. A run whose blocks leave the box (a depth edge inside the run, a long
// band) sets `overflow` and is walked again with direct touches; that is
// about 3% of runs on a furnished room at the default truncation.
struct Gathered {
  ivec3 base;
  uvec2 bits;     // bit x + 4y + 16z of the box; .x holds bits 0..31, .y 32..63
  bool empty;     // no band met yet (base unset)
  bool overflow;  // a block fell outside the box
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

// Sets block c's bit when `take` holds.
void gather_block(ivec3 c, bool take, inout Gathered g) {
  ivec3 o = c - g.base;
  bool inside = all(greaterThanEqual(o, ivec3(0))) && all(lessThan(o, ivec3(4)));
  uint index = uint(o.x + 4 * o.y + 16 * o.z) & 63u;
  uint bit = 1u << (index & 31u);
  g.bits.x |= (take && inside && index < 32u) ? bit : 0u;
  g.bits.y |= (take && inside && index >= 32u) ? bit : 0u;
  g.overflow = g.overflow || (take && !inside);
}

// A 3-D DDA over the block grid along one band: the current cell, where the
// segment (t in 0..1) leaves it on each axis, and how far t goes per cell.
struct BandWalk {
  ivec3 cell;
  ivec3 last;
  ivec3 step_dir;
  vec3 t_max;
  vec3 t_delta;
  bool walking;  // false once the walk has reached `last` or t > 1
};

// One DDA step written with selects instead of branches: gathers the current
// cell, then crosses the nearest cell boundary (ties: x, then y, then z) or
// ends the walk. The same decisions as the loop in walk_band_loop.
void gather_and_step(inout BandWalk w, inout Gathered g) {
  gather_block(w.cell, w.walking, g);
  bool along_x = w.t_max.x <= w.t_max.y && w.t_max.x <= w.t_max.z;
  bool along_y = !along_x && w.t_max.y <= w.t_max.z;
  bool along_z = !along_x && !along_y;
  float t = along_x ? w.t_max.x : (along_y ? w.t_max.y : w.t_max.z);
  w.walking = w.walking && w.cell != w.last && t <= 1.0;
  w.cell.x += (w.walking && along_x) ? w.step_dir.x : 0;
  w.cell.y += (w.walking && along_y) ? w.step_dir.y : 0;
  w.cell.z += (w.walking && along_z) ? w.step_dir.z : 0;
  w.t_max.x = (w.walking && along_x) ? w.t_max.x + w.t_delta.x : w.t_max.x;
  w.t_max.y = (w.walking && along_y) ? w.t_max.y + w.t_delta.y : w.t_max.y;
  w.t_max.z = (w.walking && along_z) ? w.t_max.z + w.t_delta.z : w.t_max.z;
}

// The DDA as a loop from the walk's current cell, gathering or (`direct`)
// touching each cell.
void walk_band_loop(inout BandWalk w, inout Gathered g, bool direct, uint max_cells) {
  for (uint i = 0u; i < max_cells; ++i) {
    if (direct) {
      touch_block(w.cell);
    } else {
      gather_block(w.cell, true, g);
    }
    if (w.cell == w.last) return;
    if (w.t_max.x <= w.t_max.y && w.t_max.x <= w.t_max.z) {
      if (w.t_max.x > 1.0) return;
      w.cell.x += w.step_dir.x;
      w.t_max.x += w.t_delta.x;
    } else if (w.t_max.y <= w.t_max.z) {
      if (w.t_max.y > 1.0) return;
      w.cell.y += w.step_dir.y;
      w.t_max.y += w.t_delta.y;
    } else {
      if (w.t_max.z > 1.0) return;
      w.cell.z += w.step_dir.z;
      w.t_max.z += w.t_delta.z;
    }
  }
  atomicAdd(counters.ray_overflows, 1u);
}

// The rays of one image row in block units: pixel u's ray through the
// camera centre `origin` is origin + z (row + rx(u) along_u) at depth z,
// with rx(u) = (u - cx) / fx. Per row rather than per pixel, so a pixel's
// band end points cost a handful of operations instead of two transforms
// (tests/reference/tsdf_fusion_reference.cpp computes them the same way).
struct RowRays {
  vec3 origin;   // camera centre / block size
  vec3 along_u;  // first column of the rotation / block size
  vec3 row;      // ((v - cy) / fy * second column + third column) / block size
};

RowRays row_rays(uint v) {
  RowRays r;
  precise float ry = (float(v) - frame.cy) * frame.inv_fy;
  vec4 m0 = frame.camera_to_world[0], m1 = frame.camera_to_world[1], m2 = frame.camera_to_world[2];
  precise vec3 origin = vec3(m0.w, m1.w, m2.w) * frame.inv_block_size;
  precise vec3 along_u = vec3(m0.x, m1.x, m2.x) * frame.inv_block_size;
  precise vec3 row = (ry * vec3(m0.y, m1.y, m2.y) + vec3(m0.z, m1.z, m2.z)) * frame.inv_block_size;
  r.origin = origin;
  r.along_u = along_u;
  r.row = row;
  return r;
}

// The DDA over the blocks of pixel u's band, set up without branches:
// lavapipe turns every branch into masked code, and an early return makes
// all the code after it conditional, which costs more than computing the
// walk for an invalid pixel and discarding it. `walking` is false for a
// pixel without valid depth.
BandWalk band_walk(uint u, RowRays rays, uint raw, out vec3 ga, out vec3 gb) {
  precise float d = float(raw) * frame.depth_unit;
  bool valid = d >= frame.depth_min && d <= frame.depth_max;

  // The band is depth d - trunc .. d + trunc along the pixel's ray.
  precise float rx = (float(u) - frame.cx) * frame.inv_fx;
  precise float z0 = max(d - frame.truncation, 1e-3);
  precise float z1 = d + frame.truncation;
  precise vec3 ray = rays.row + rx * rays.along_u;
  precise vec3 a = rays.origin + z0 * ray;  // in block units
  precise vec3 b = rays.origin + z1 * ray;
  ga = a;
  gb = b;
  precise vec3 dir = gb - ga;

  BandWalk w;
  w.cell = ivec3(floor(ga));
  w.last = ivec3(floor(gb));
  w.walking = valid;
  // Per axis: how far t goes per cell, and where the segment first leaves
  // the start cell; an axis the band does not move along never steps.
  bvec3 moving = notEqual(dir, vec3(0.0));
  bvec3 forward = greaterThan(dir, vec3(0.0));
  precise vec3 inv_len = 1.0 / abs(dir);
  precise vec3 to_boundary_up = floor(ga) + 1.0 - ga;
  precise vec3 to_boundary_down = ga - floor(ga);
  precise vec3 to_boundary = mix(to_boundary_down, to_boundary_up, forward);
  precise vec3 t_first = to_boundary * inv_len;
  w.t_delta = mix(vec3(2.0), inv_len, moving);
  w.t_max = mix(vec3(2.0), t_first, moving);
  w.step_dir = ivec3(mix(ivec3(0), mix(ivec3(-1), ivec3(1), forward), moving));
  return w;
}

// Walks the blocks of pixel (u, v)'s band; each goes to gather_block, or,
// with `direct`, straight to touch_block.
void walk_pixel(uint u, RowRays rays, uint raw, inout Gathered gathered, bool direct) {
  vec3 ga, gb;
  BandWalk w = band_walk(u, rays, raw, ga, gb);
  if (direct) {
    if (w.walking) walk_band_loop(w, gathered, true, MAX_CELLS_PER_RAY);
    return;
  }
  // The box is centred on the first band the run meets (which is at most one
  // block long at the default truncation), 1.5 blocks each way.
  bool first = gathered.empty && w.walking;
  gathered.base = first ? ivec3(floor(0.5 * (ga + gb) - 1.5)) : gathered.base;
  gathered.empty = gathered.empty && !w.walking;
  // A band at the default truncation crosses at most four blocks: those
  // steps run without branches, and only longer bands (oblique rays, larger
  // truncation) go on in the loop. lavapipe runs a loop for every lane until
  // the last lane leaves it, so the loop costs little when no lane is in it.
  gather_and_step(w, gathered);
  gather_and_step(w, gathered);
  gather_and_step(w, gathered);
  gather_and_step(w, gathered);
  if (w.walking) walk_band_loop(w, gathered, false, MAX_CELLS_PER_RAY - 4u);
}

// The 32-bit word holding pixel k of the run, by selects: indexing a vector
// with a loop counter puts it in memory on lavapipe.
uint depth_word(uvec4 first, uvec4 second, uint k) {
  uvec4 quad = k < 8u ? first : second;
  uint j = (k >> 1) & 3u;
  return j == 0u ? quad.x : (j == 1u ? quad.y : (j == 2u ? quad.z : quad.w));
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

  RowRays rays = row_rays(v);
  Gathered gathered;
  gathered.base = ivec3(0);
  gathered.bits = uvec2(0u);
  gathered.empty = true;
  gathered.overflow = false;
  uint run_end = min(RUN_LENGTH, width - u0);
  for (uint k = 0u; k < run_end; ++k) {
    uint word = depth_word(first, second, k);
    walk_pixel(u0 + k, rays, (k & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16), gathered, false);
  }
  if (gathered.overflow) {
    for (uint k = 0u; k < run_end; ++k) {
      uint word = depth_word(first, second, k);
      walk_pixel(u0 + k, rays, (k & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16), gathered, true);
    }
    return;
  }
  // All lanes touch their next block together, lowest bit first.
  for (uint i = 0u; i < 64u; ++i) {
    if (gathered.bits == uvec2(0u)) break;
    bool low = gathered.bits.x != 0u;
    uint index = low ? uint(findLSB(gathered.bits.x)) : 32u + uint(findLSB(gathered.bits.y));
    touch_block(gathered.base + ivec3(int(index & 3u), int((index >> 2) & 3u), int(index >> 4)));
    if (low) {
      gathered.bits.x &= gathered.bits.x - 1u;
    } else {
      gathered.bits.y &= gathered.bits.y - 1u;
    }
  }
}
