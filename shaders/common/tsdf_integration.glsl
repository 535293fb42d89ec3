// The body of fusion/integrate_tsdf.comp and fusion/integrate_tsdf_semantics.comp.

// Projective TSDF integration: one workgroup per block of the work list, one
// invocation per x-row of 8 voxels, read and written as two quads per field.
// With FUSE_SEMANTICS defined (integrate_tsdf_semantics.comp) the same
// invocation then fuses the row's class confidences
// (shaders/common/semantic_update.glsl) from the pixels this projection
// found, so semantic fusion costs no second projection of the block.
// Each voxel projects into the depth image (nearest pixel); where the depth
// is valid and the voxel lies no deeper than the truncation band behind the
// surface, the truncated distance and the pixel colour join a running
// average, weight capped at max_weight. Each block is also listed, once per
// collection epoch, as a candidate for the garbage collector: only blocks
// that changed can have lost their surface.

#define BLOCK_HASH_BINDING 0
#define BLOCK_HASH_READONLY
#include "common/block_hash.glsl"
#define VOXEL_PAGES_BINDING 1
#include "common/voxel_pool.glsl"
#define FRAME_BINDING 2
#define PIXEL_SAMPLES_BINDING 3
#include "common/frame.glsl"
#define MAP_COUNTERS_BINDING 5
#include "common/map_state.glsl"
#ifdef FUSE_SEMANTICS
#define SEMANTIC_PAGES_BINDING 8
#define PIXELS_BINDING 9
#include "common/semantic_update.glsl"
#else
const uint NO_PIXEL = 0xFFFFFFFFu;
#endif

layout(local_size_x = 64) in;
// Whether frames carry colour: a pipeline variant rather than a branch on
// a frame constant, since lavapipe runs such a branch around a memory read
// tens of times slower than the code without it.
layout(constant_id = 1) const bool INTEGRATE_COLOR = true;
layout(std430, set = 0, binding = 4) readonly buffer Work { uint work_entries[]; };
layout(std430, set = 0, binding = 6) buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 7) writeonly buffer Candidates { uint gc_candidates[]; };
layout(push_constant) uniform Push {
  uint first;          // offset into work_entries
  uint count;
  uint from_counters;  // 1: count is counters.touched_count
  float band;          // semantic band half-width, metres (FUSE_SEMANTICS)
} pc;

uint blend_color(uint old_rgba, uint new_rgba, float w, float inv_nw) {
  vec3 old_c = vec3(old_rgba & 0xFFu, (old_rgba >> 8) & 0xFFu, (old_rgba >> 16) & 0xFFu);
  vec3 new_c = vec3(new_rgba & 0xFFu, (new_rgba >> 8) & 0xFFu, (new_rgba >> 16) & 0xFFu);
  precise vec3 c = (old_c * w + new_c) * inv_nw;
  uvec3 q = uvec3(clamp(roundEven(c), 0.0, 255.0));
  return q.x | (q.y << 8) | (q.z << 16);
}

// Integrates the voxel at global coordinate g (tsdf and weight as raw bits).
// Returns the voxel's pixel when the voxel lies within the semantic band of
// its depth, else NO_PIXEL.
uint integrate_voxel(ivec3 g, inout uint tsdf_bits, inout uint weight_bits, inout uint rgba) {
  precise vec3 p = vec3(g) * frame.voxel_size;
  vec3 c = transform_point(frame.world_to_camera, p);
  if (c.z <= 0.0) return NO_PIXEL;
  precise float inv_z = 1.0 / c.z;
  precise float u = frame.fx * (c.x * inv_z) + frame.cx;
  precise float v = frame.fy * (c.y * inv_z) + frame.cy;
  precise float ur = floor(u + 0.5);
  precise float vr = floor(v + 0.5);
  if (ur < 0.0 || vr < 0.0 || ur >= float(frame.width) || vr >= float(frame.height)) return NO_PIXEL;
  uint pixel = uint(vr) * frame.width + uint(ur);
  uvec2 sample_at = pixel_samples[pixel];
  precise float d = float(sample_at.x) * frame.depth_unit;
  if (d < frame.depth_min || d > frame.depth_max) return NO_PIXEL;
  precise float sdf = d - c.z;
  if (sdf < -frame.truncation) return NO_PIXEL;
  precise float tsdf = min(1.0, sdf * frame.inv_truncation);

  precise float w = uintBitsToFloat(weight_bits);
  precise float inv_nw = 1.0 / (w + 1.0);
  precise float blended = (uintBitsToFloat(tsdf_bits) * w + tsdf) * inv_nw;
  tsdf_bits = floatBitsToUint(blended);
  if (INTEGRATE_COLOR) rgba = blend_color(rgba, sample_at.y, w, inv_nw);
  weight_bits = floatBitsToUint(min(w + 1.0, frame.max_weight));
  return abs(sdf) > pc.band ? NO_PIXEL : pixel;
}

void main() {
  uint item = flat_workgroup_index();
  uint count = pc.from_counters != 0u ? counters.touched_count : pc.count;
  if (item >= count) return;
  uint e = work_entries[pc.first + item];
  uint slot = hash_entries[e].slot;
  if (slot == SLOT_UNASSIGNED) return;  // no room this submission: repaired later
  ivec3 block = unpack_block_key(hash_entries[e].key);

  uint row = gl_LocalInvocationID.x;  // y = row % 8, z = row / 8
  if (row == 0u && slots[slot].candidate_epoch != frame.gc_epoch) {
    // One workgroup per block in a dispatch: no other invocation writes here.
    slots[slot].candidate_epoch = frame.gc_epoch;
    gc_candidates[atomicAdd(counters.gc_candidates, 1u)] = slot;
  }

  ivec3 g = block * int(BLOCK_SIDE) + ivec3(0, int(row & 7u), int(row >> 3));
  uint q = 2u * row;
  uvec4 t0 = load_voxel_quad(slot, FIELD_TSDF, q), t1 = load_voxel_quad(slot, FIELD_TSDF, q + 1u);
  uvec4 w0 = load_voxel_quad(slot, FIELD_WEIGHT, q), w1 = load_voxel_quad(slot, FIELD_WEIGHT, q + 1u);
  uvec4 c0 = load_voxel_quad(slot, FIELD_COLOR, q), c1 = load_voxel_quad(slot, FIELD_COLOR, q + 1u);
  // Unrolled by hand: a loop would index the quads dynamically, which
  // lavapipe spills to memory.
  uvec4 pa, pb;
  pa.x = integrate_voxel(g + ivec3(0, 0, 0), t0.x, w0.x, c0.x);
  pa.y = integrate_voxel(g + ivec3(1, 0, 0), t0.y, w0.y, c0.y);
  pa.z = integrate_voxel(g + ivec3(2, 0, 0), t0.z, w0.z, c0.z);
  pa.w = integrate_voxel(g + ivec3(3, 0, 0), t0.w, w0.w, c0.w);
  pb.x = integrate_voxel(g + ivec3(4, 0, 0), t1.x, w1.x, c1.x);
  pb.y = integrate_voxel(g + ivec3(5, 0, 0), t1.y, w1.y, c1.y);
  pb.z = integrate_voxel(g + ivec3(6, 0, 0), t1.z, w1.z, c1.z);
  pb.w = integrate_voxel(g + ivec3(7, 0, 0), t1.w, w1.w, c1.w);
  store_voxel_quad(slot, FIELD_TSDF, q, t0);
  store_voxel_quad(slot, FIELD_TSDF, q + 1u, t1);
  store_voxel_quad(slot, FIELD_WEIGHT, q, w0);
  store_voxel_quad(slot, FIELD_WEIGHT, q + 1u, w1);
  store_voxel_quad(slot, FIELD_COLOR, q, c0);
  store_voxel_quad(slot, FIELD_COLOR, q + 1u, c1);
#ifdef FUSE_SEMANTICS
  update_semantic_row(slot, slots[slot].generation, row, pa, pb);
#endif
}
