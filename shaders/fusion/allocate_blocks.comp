#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Allocation: every valid depth pixel walks the blocks its ray crosses within
// the truncation band (3-D DDA over the block grid) and inserts each into the
// hash table. New entries go on the pending list (plan_assign hands them
// slots next); every entry this frame touches is stamped and listed once, and
// that list is what integration visits.
//
// Each invocation walks a run of 32 pixels of one row, read as four 16-byte
// loads, gathers the distinct blocks the run crosses as bits in registers,
// and touches them after the walk. Neighbouring pixels cross nearly the same
// blocks, so the hash table sees each block a few times per frame rather
// than once per pixel. The walk's loop holds no memory access: lavapipe runs
// a loop body, ifs and all, for every lane until the last lane is done, so
// hash probes inside it would run at every step of every ray. (Runs of 16
// pixels made the pass 35% slower on a furnished room; one pixel per
// invocation, pooling through subgroup operations, three times slower.)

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
const uint RUN_LENGTH = 32u;
// The band spans at most 2 * 16 voxels = 4 blocks; a DDA over a segment of
// length L blocks visits at most 3 * (L + 1) cells.
const uint MAX_CELLS_PER_RAY = 32u;
// A time past every crossing of a band (t runs over 0..1).
const float BEYOND = 3.0e38;

// The distinct blocks a run crossed, as bits of two 4x4x4 boxes of blocks:
// setting a bit is a few register operations, where comparing against a
// list of blocks costs one compare per entry at every step. The first box
// goes around the band of the run's middle pixel (or, when that pixel has
// no valid depth, the first band the run meets), the second around the
// first band that leaves the first box (a depth edge inside the run, a
// slanted surface). A run with a band outside both sets `overflow` and is
// walked again with direct touches: 0.2% of runs on a furnished room at the
// default truncation and on the desk sample (3% with one box).
struct Gathered {
  ivec3 base, base2;
  uint64_t bits, bits2;  // bit x + 4y + 16z of each box
  bool empty, empty2;    // box not placed yet
  bool overflow;         // a block fell outside both boxes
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

bool in_box(ivec3 o) { return all(greaterThanEqual(o, ivec3(0))) && all(lessThan(o, ivec3(4))); }
int box_index(ivec3 o) { return o.x + 4 * o.y + 16 * o.z; }

// The bits of four cells of a box, given as box indices.
uint64_t box_bits(ivec4 index) {
  uvec4 i = uvec4(index & 63);
  uint64_t one = uint64_t(1);
  return (one << i.x) | (one << i.y) | (one << i.z) | (one << i.w);
}

// Sets block c's bit in the first box, or `overflow` when it lies outside
// (the loop for long bands, which are rare, does not try the second box).
void gather_block(ivec3 c, inout Gathered g) {
  ivec3 o = c - g.base;
  bool inside = in_box(o);
  g.bits |= inside ? (uint64_t(1) << uint(box_index(o) & 63)) : uint64_t(0);
  g.overflow = g.overflow || !inside;
}

// A pixel's band as the blocks it crosses: the segment from `a` to `b` (in
// block units) starts in cell `first` and ends in cell `last`, crossing
// |last - first| cell boundaries on each axis, the first of them at t_first
// (t in 0..1 along the segment) and then every t_delta. The cells it visits
// are those of a 3-D DDA that steps, of the axes not yet at `last`, the one
// whose next boundary comes first (ties: x, then y, then z); bounded so, it
// ends exactly at `last` whatever the rounding.
struct Band {
  ivec3 first;
  ivec3 last;
  ivec3 step_dir;
  ivec3 crossings;  // boundaries crossed per axis
  vec3 t_first;
  vec3 t_delta;
  bool valid;       // valid depth
};

// The DDA as a loop from the band's first cell, gathering or (`direct`)
// touching each cell. Takes the same decisions as short_band_cells and as tests/reference/tsdf_fusion_reference.cpp.
void walk_band_loop(Band band, inout Gathered g, bool direct) {
  ivec3 cell = band.first;
  ivec3 left = band.crossings;
  vec3 t_max = band.t_first;
  for (uint i = 0u; i < MAX_CELLS_PER_RAY; ++i) {
    if (direct) {
      touch_block(cell);
    } else {
      gather_block(cell, g);
    }
    if (left == ivec3(0)) return;
    vec3 t = mix(vec3(BEYOND), t_max, greaterThan(left, ivec3(0)));
    int axis = (t.x <= t.y && t.x <= t.z) ? 0 : (t.y <= t.z ? 1 : 2);
    cell[axis] += band.step_dir[axis];
    t_max[axis] += band.t_delta[axis];
    left[axis] -= 1;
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

// Pixel u's band, set up without branches: lavapipe turns every branch into
// masked code, and an early return makes all the code after it conditional,
// which costs more than computing the band of an invalid pixel and
// discarding it.
Band pixel_band(uint u, RowRays rays, uint raw, out vec3 ga, out vec3 gb) {
  precise float d = float(raw) * frame.depth_unit;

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

  Band band;
  band.valid = d >= frame.depth_min && d <= frame.depth_max;
  band.first = ivec3(floor(ga));
  band.last = ivec3(floor(gb));
  band.crossings = abs(band.last - band.first);
  bvec3 forward = greaterThan(dir, vec3(0.0));
  band.step_dir = mix(ivec3(-1), ivec3(1), forward);
  // An axis the band does not move along crosses nothing, so its t values
  // are never used (and may be infinite).
  precise vec3 inv_len = 1.0 / abs(dir);
  precise vec3 to_boundary_up = floor(ga) + 1.0 - ga;
  precise vec3 to_boundary_down = ga - floor(ga);
  precise vec3 to_boundary = mix(to_boundary_down, to_boundary_up, forward);
  precise vec3 t_first = to_boundary * inv_len;
  band.t_first = t_first;
  band.t_delta = inv_len;
  return band;
}

// The box around a band (which is at most one block long at the default
// truncation), 1.5 blocks each way from its middle.
ivec3 box_around(vec3 ga, vec3 gb) { return ivec3(floor(0.5 * (ga + gb) - 1.5)); }

// Whether the box at `base` holds a short band's cells: they lie in the box
// spanned by its first and last cell, so it is enough that it holds those.
bool box_holds(ivec3 base, Band band) { return in_box(band.first - base) && in_box(band.last - base); }

// The middle cells of a band that crosses at most three boundaries (at the
// default truncation nearly all do): such a band visits at most four cells,
// its first cell, the one after its first crossing, the one before its last
// crossing, and its last cell (with fewer crossings some coincide). Of the
// DDA only the axes of the first and the last crossing are needed, which is
// a few selects.
void short_band_cells(Band band, out ivec3 after_first, out ivec3 before_last) {
  bvec3 moving = greaterThan(band.crossings, ivec3(0));
  vec3 t_first = mix(vec3(BEYOND), band.t_first, moving);
  // The first crossing: the least (t, axis) of the axes that move.
  bool first_x = moving.x && t_first.x <= t_first.y && t_first.x <= t_first.z;
  bool first_y = !first_x && moving.y && t_first.y <= t_first.z;
  bool first_z = !first_x && !first_y && moving.z;
  // The last crossing: the greatest (t, axis) of each moving axis's last
  // boundary, the second at t_first + t_delta when it crosses two.
  precise vec3 t_second = band.t_first + band.t_delta;
  vec3 t_last = mix(vec3(-BEYOND), mix(band.t_first, t_second, greaterThan(band.crossings, ivec3(1))), moving);
  bool last_z = moving.z && t_last.z >= t_last.x && t_last.z >= t_last.y;
  bool last_y = !last_z && moving.y && t_last.y >= t_last.x;
  bool last_x = !last_z && !last_y && moving.x;
  after_first = band.first + band.step_dir * ivec3(bvec3(first_x, first_y, first_z));
  before_last = band.last - band.step_dir * ivec3(bvec3(last_x, last_y, last_z));
}

// Walks the blocks of pixel u's band; each goes to gather_block, or, with
// `direct`, straight to touch_block.
void walk_pixel(uint u, RowRays rays, uint raw, inout Gathered g, bool direct) {
  vec3 ga, gb;
  Band band = pixel_band(u, rays, raw, ga, gb);
  if (direct) {
    if (band.valid) walk_band_loop(band, g, true);
    return;
  }
  // Without a box yet, the box goes around this band.
  ivec3 around = box_around(ga, gb);
  bool first_band = g.empty && band.valid;
  g.base = first_band ? around : g.base;
  g.empty = g.empty && !band.valid;

  ivec3 after_first, before_last;
  short_band_cells(band, after_first, before_last);

  // A band the first box does not hold goes to the second, placed around
  // the first such band.
  bool short_band = band.crossings.x + band.crossings.y + band.crossings.z <= 3;
  bool gathers = band.valid && short_band;
  bool in_first_box = box_holds(g.base, band);
  bool opens_second = g.empty2 && gathers && !in_first_box;
  g.base2 = opens_second ? around : g.base2;
  g.empty2 = g.empty2 && !opens_second;
  bool in_second_box = box_holds(g.base2, band);
  // A cell's bit in a box is index(cell) - index(base): the index is linear.
  ivec4 cells = ivec4(box_index(band.first), box_index(band.last), box_index(after_first), box_index(before_last));
  g.bits |= (gathers && in_first_box) ? box_bits(cells - box_index(g.base)) : uint64_t(0);
  g.bits2 |= (gathers && !in_first_box && in_second_box) ? box_bits(cells - box_index(g.base2)) : uint64_t(0);
  g.overflow = g.overflow || (gathers && !in_first_box && !in_second_box);
  // Longer bands (oblique rays, larger truncation) take the loop, which
  // lavapipe runs only when some lane needs it.
  if (band.valid && !short_band) walk_band_loop(band, g, false);
}

// The raw depth of pixel k of the run from its four quads, by selects:
// indexing a vector with a loop counter puts it in memory on lavapipe.
uint raw_depth(uvec4 q0, uvec4 q1, uvec4 q2, uvec4 q3, uint k) {
  uvec4 quad = k < 16u ? (k < 8u ? q0 : q1) : (k < 24u ? q2 : q3);
  uint j = (k >> 1) & 3u;
  uint word = j == 0u ? quad.x : (j == 1u ? quad.y : (j == 2u ? quad.z : quad.w));
  return (k & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16);
}

// Touches the blocks of a box's bits; all lanes touch their next block
// together, lowest bit first.
void touch_box(ivec3 base, uint64_t box) {
  uvec2 bits = unpackUint2x32(box);
  for (uint i = 0u; i < 64u; ++i) {
    if (bits == uvec2(0u)) break;
    bool low = bits.x != 0u;
    uint index = low ? uint(findLSB(bits.x)) : 32u + uint(findLSB(bits.y));
    touch_block(base + ivec3(int(index & 3u), int((index >> 2) & 3u), int(index >> 4)));
    if (low) {
      bits.x &= bits.x - 1u;
    } else {
      bits.y &= bits.y - 1u;
    }
  }
}

void main() {
  uint width = frame.width;
  uint runs_per_row = (width + RUN_LENGTH - 1u) / RUN_LENGTH;
  uint run = flat_invocation_index();
  uint v = run / runs_per_row;
  if (v >= frame.height) return;
  uint u0 = (run % runs_per_row) * RUN_LENGTH;
  // Rows are padded to a multiple of 8 pixels, so a run is 1 to 4 quads.
  uint q = (v * frame.depth_pitch + u0) >> 3;
  uvec4 q0 = depth_quads[q];
  uvec4 q1 = u0 + 8u < width ? depth_quads[q + 1u] : uvec4(0u);
  uvec4 q2 = u0 + 16u < width ? depth_quads[q + 2u] : uvec4(0u);
  uvec4 q3 = u0 + 24u < width ? depth_quads[q + 3u] : uvec4(0u);

  RowRays rays = row_rays(v);
  Gathered gathered;
  gathered.base = ivec3(0);
  gathered.base2 = ivec3(0);
  gathered.bits = uint64_t(0);
  gathered.bits2 = uint64_t(0);
  gathered.empty = true;
  gathered.empty2 = true;
  gathered.overflow = false;
  uint run_end = min(RUN_LENGTH, width - u0);
  {
    // The run's bands drift less from its middle than from its first pixel:
    // this cut the pass by 7-11% (runs of 16) against placing the box at
    // the first band.
    uint k = min(run_end - 1u, RUN_LENGTH / 2u - 1u);
    vec3 ga, gb;
    Band band = pixel_band(u0 + k, rays, raw_depth(q0, q1, q2, q3, k), ga, gb);
    gathered.base = box_around(ga, gb);
    gathered.empty = !band.valid;
  }
  for (uint k = 0u; k < run_end; ++k) walk_pixel(u0 + k, rays, raw_depth(q0, q1, q2, q3, k), gathered, false);
  if (gathered.overflow) {
    for (uint k = 0u; k < run_end; ++k) walk_pixel(u0 + k, rays, raw_depth(q0, q1, q2, q3, k), gathered, true);
    return;
  }
  touch_box(gathered.base, gathered.bits);
  touch_box(gathered.base2, gathered.bits2);
}
