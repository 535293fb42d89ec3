// The body of fusion/integrate_tsdf.comp and fusion/integrate_tsdf_layers.comp.

// Projective TSDF integration of one frame:
// one workgroup per block of the work list, one invocation per x-row of 8
// voxels, read and written as two quads per field. Each voxel projects into
// the depth image (nearest pixel); where the depth is valid and the voxel
// lies no deeper than the truncation band behind the surface, the truncated
// distance and the pixel colour join a running average, weight capped at
// max_weight. Each block is also listed, once per collection epoch, as a
// candidate for the garbage collector: only blocks that changed can have
// lost their surface.
//
// With voxel layers (engine/fusion/voxel_layer.h; integrate_tsdf_layers.comp
// defines LIST_LAYER_QUADS), the same projection also lists the quads whose
// layer state the frame changes, with the pixels it found (common/
// layer_work.glsl), and settles the rows' generations (common/
// layer_rows.glsl); each layer's own pass then updates the listed quads.
// Without UPDATE_TSDF the pass only lists: how a frame that touched more
// blocks than the list held is listed once the list has grown.

#define BLOCK_HASH_BINDING 0
#define BLOCK_HASH_READONLY
#include "common/block_hash.glsl"
#define VOXEL_POOL_BINDING 1
#define VOXEL_PAGE_BINDING 8
#define VOXEL_TEXELS_BINDING 9
#include "common/voxel_pool.glsl"
#define FRAME_BINDING 2
#define PIXEL_SAMPLES_BINDING 3
#include "common/frame.glsl"
#include "common/no_pixel.glsl"
#define MAP_COUNTERS_BINDING 5
#include "common/map_state.glsl"
#ifdef LIST_LAYER_QUADS
#define LAYER_ROWS_BINDING 10
#define LAYER_ROWS_PAGE_BINDING 11
#include "common/layer_rows.glsl"
#define LAYER_WORK_BINDING 12
#include "common/layer_work.glsl"
#endif

layout(local_size_x = 64) in;
// Whether frames carry colour: a pipeline variant rather than a branch on
// a frame constant, since lavapipe runs such a branch around a memory read
// tens of times slower than the code without it.
layout(constant_id = 1) const bool INTEGRATE_COLOR = true;
// Fold the frame into the TSDF and colour (false: list the layers' quads only).
layout(constant_id = 14) const bool UPDATE_TSDF = true;
layout(std430, set = 0, binding = 4) readonly buffer Work { uint work_entries[]; };
layout(std430, set = 0, binding = 6) buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 7) writeonly buffer Candidates { uint gc_candidates[]; };
layout(push_constant) uniform Push {
  uint first;          // offset into work_entries
  uint count;
  uint from_counters;  // 1: count is counters.touched_count
  float band;          // the layers' band half-width, metres (LIST_LAYER_QUADS)
} pc;

uint blend_color(uint old_rgba, uint new_rgba, float w, float inv_nw) {
  vec3 old_c = vec3(old_rgba & 0xFFu, (old_rgba >> 8) & 0xFFu, (old_rgba >> 16) & 0xFFu);
  vec3 new_c = vec3(new_rgba & 0xFFu, (new_rgba >> 8) & 0xFFu, (new_rgba >> 16) & 0xFFu);
  precise vec3 c = (old_c * w + new_c) * inv_nw;
  uvec3 q = uvec3(clamp(roundEven(c), 0.0, 255.0));
  return q.x | (q.y << 8) | (q.z << 16);
}

// A voxel's new TSDF sample when the voxel is not updated (any value above 1).
const float NO_SAMPLE = 2.0;

// What the frame says about four voxels along x: each one's new TSDF sample
// (NO_SAMPLE: not updated), its pixel's colour, and its pixel when the voxel
// lies within the semantic band of the pixel's depth (else NO_PIXEL).
struct QuadSamples {
  vec4 tsdf;
  uvec4 rgba;
  uvec4 pixel;
};

// Projects the voxel at global coordinate g into the depth image (nearest
// pixel). Where the depth is valid and the voxel lies no deeper than the
// truncation band behind it, the voxel gets a sample.
void sample_voxel(ivec3 g, out float tsdf_sample, out uint rgba, out uint pixel_seen) {
  tsdf_sample = NO_SAMPLE;
  rgba = 0u;
  pixel_seen = NO_PIXEL;
  precise vec3 p = vec3(g) * frame.voxel_size;
  vec3 c = transform_point(frame.world_to_camera, p);
  if (c.z <= 0.0) return;
  precise float inv_z = 1.0 / c.z;
  precise float u = frame.fx * (c.x * inv_z) + frame.cx;
  precise float v = frame.fy * (c.y * inv_z) + frame.cy;
  precise float ur = floor(u + 0.5);
  precise float vr = floor(v + 0.5);
  if (ur < 0.0 || vr < 0.0 || ur >= float(frame.width) || vr >= float(frame.height)) return;
  uint pixel = uint(vr) * frame.width + uint(ur);
  uvec2 sample_at = texelFetch(pixel_texels, int(pixel)).xy;
  precise float d = float(sample_at.x) * frame.depth_unit;
  if (d < frame.depth_min || d > frame.depth_max) return;
  precise float sdf = d - c.z;
  if (sdf < -frame.truncation) return;
  tsdf_sample = min(1.0, sdf * frame.inv_truncation);
  rgba = sample_at.y;
  pixel_seen = abs(sdf) > pc.band ? NO_PIXEL : pixel;
}

QuadSamples sample_quad(ivec3 g) {
  QuadSamples s;
  sample_voxel(g, s.tsdf.x, s.rgba.x, s.pixel.x);
  sample_voxel(g + ivec3(1, 0, 0), s.tsdf.y, s.rgba.y, s.pixel.y);
  sample_voxel(g + ivec3(2, 0, 0), s.tsdf.z, s.rgba.z, s.pixel.z);
  sample_voxel(g + ivec3(3, 0, 0), s.tsdf.w, s.rgba.w, s.pixel.w);
  return s;
}

// Folds the samples into quad q of the block in `slot`: the TSDF and the
// colour join running averages, the weight grows by one up to max_weight.
void blend_quad(uint slot, uint q, QuadSamples s) {
  bvec4 sampled = lessThanEqual(s.tsdf, vec4(1.0));
  uvec4 words = load_voxel_quad(slot, FIELD_SAMPLE, q);
  precise vec4 w = sample_weight(words);
  precise vec4 inv_nw = 1.0 / (w + 1.0);
  precise vec4 blended = (sample_tsdf(words) * w + s.tsdf) * inv_nw;
  store_voxel_quad(slot, FIELD_SAMPLE, q, mix(words, pack_samples(blended, min(w + 1.0, frame.max_weight)), sampled));
  if (INTEGRATE_COLOR) {
    uvec4 rgba = load_voxel_quad(slot, FIELD_COLOR, q);
    uvec4 blended_rgba = uvec4(blend_color(rgba.x, s.rgba.x, w.x, inv_nw.x), blend_color(rgba.y, s.rgba.y, w.y, inv_nw.y),
                               blend_color(rgba.z, s.rgba.z, w.z, inv_nw.z), blend_color(rgba.w, s.rgba.w, w.w, inv_nw.w));
    store_voxel_quad(slot, FIELD_COLOR, q, mix(rgba, blended_rgba, sampled));
  }
}

#ifdef LIST_LAYER_QUADS
void list_layer_item(uint at, uvec4 item) {
  if (at < layer_work.items.length()) {
    layer_work.items[at] = item;
  } else {
    atomicAdd(layer_work.lost_items, 1u);
  }
}

// Lists the quads of row `row` of the block in `slot` (generation
// `generation`) whose layer state this frame changes, as row_change says
// (pa, pb: the quads' pixels, NO_PIXEL outside the band). Such a row takes
// the slot's generation here, since its two quads go to different
// invocations of the layers' passes. One atomic per listing lane reserves
// its items (cheaper on lavapipe than pooling a subgroup's with subgroup
// arithmetic: integration 0.1-0.2 ms a frame less); their order does not
// matter, every quad being updated on its own.
void list_layer_row(uint slot, uint generation, uint row, uvec4 pa, uvec4 pb) {
  RowChange change = row_change(slot, generation, row, pa, pb);
  uint n = uint(change.quad_a) + uint(change.quad_b);
  uint base = 0u;
  if (n > 0u) base = atomicAdd(layer_work.item_count, n);
  uint q = 2u * row;
  if (change.quad_a) list_layer_item(base, pack_layer_item(slot, q, change.stale, pa));
  if (change.quad_b) list_layer_item(base + uint(change.quad_a), pack_layer_item(slot, q + 1u, change.stale, pb));
  if (change.takes_generation) store_row_generation(slot, row, generation);
}
#endif

void main() {
  uint item = flat_workgroup_index();
  uint count = pc.from_counters != 0u ? counters.touched_count : pc.count;
  if (item >= count) return;
  uint e = work_entries[pc.first + item];
  uint slot = hash_entries[e].slot;
  if (slot == SLOT_UNASSIGNED) return;  // no room this submission: repaired later
  ivec3 block = unpack_block_key(hash_entries[e].key);

  uint row = gl_LocalInvocationID.x;  // y = row % 8, z = row / 8
  if (UPDATE_TSDF && row == 0u && slots[slot].candidate_epoch != frame.gc_epoch) {
    // One workgroup per block in a dispatch: no other invocation writes here.
    slots[slot].candidate_epoch = frame.gc_epoch;
    gc_candidates[atomicAdd(counters.gc_candidates, 1u)] = slot;
  }

  // The row's samples first, its voxels after, and only for quads that got
  // a sample: lanes whose quads got none skip their reads and writes
  // (lavapipe still runs the code for the SIMD group, masked, but a masked
  // lane's memory access is skipped). Voxels deep behind the surface are
  // left alone.
  ivec3 g = block * int(BLOCK_SIDE) + ivec3(0, int(row & 7u), int(row >> 3));
  uint q = 2u * row;
  QuadSamples a = sample_quad(g), b = sample_quad(g + ivec3(4, 0, 0));
  if (UPDATE_TSDF) {
    if (any(lessThanEqual(a.tsdf, vec4(1.0)))) blend_quad(slot, q, a);
    if (any(lessThanEqual(b.tsdf, vec4(1.0)))) blend_quad(slot, q + 1u, b);
  }
#ifdef LIST_LAYER_QUADS
  list_layer_row(slot, slots[slot].generation, row, a.pixel, b.pixel);
#endif
}
