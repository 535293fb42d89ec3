#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Semantic fusion (seed 002, eq. 1-4): every voxel of every block the frame
// touched that lies within the semantic band of its pixel's depth
// (|d - z| <= band, at most the truncation band: each pixel updates the
// voxels at its surface) folds that pixel's class-confidence vector into
// its own as a running average weighted by the pixel's reliability
// W_F = W^D(depth) * W^B (W^B only for the layout classes):
//   C_t = (W_{t-1} C_{t-1} + W_F c) / (W_{t-1} + W_F),  W_t = W_{t-1} + W_F.
// One workgroup per block, one invocation per x-row of 8 voxels, handled as
// two quads of 4 voxels with vector arithmetic. Every row carries the slot
// generation its state belongs to; a row whose generation is not its
// slot's (a new block, or a freed slot given to another block) starts from
// zero. Rows need nothing from each other, so the pass has no barrier and
// no shared memory: on lavapipe a workgroup barrier costs about 20 us a
// workgroup (docs/lavapipe.md), more than the whole update of a block.
//
// Pixel records (engine/fusion/semantic_fusion.cpp): word 0 holds W^D (low
// 16 bits) and W^D * W^B (high 16 bits) as 16-bit fixed point; words
// 1 .. ceil(C / 4) hold the confidences as 8-bit fixed point, class c in
// byte c % 4 of word 1 + c / 4.

#define BLOCK_HASH_BINDING 0
#define BLOCK_HASH_READONLY
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"
#define SEMANTIC_PAGES_BINDING 2
#include "common/semantic_pool.glsl"
#define FRAME_BINDING 3
#define DEPTH_BINDING 4
#include "common/frame.glsl"

layout(local_size_x = 64) in;
// Positions of the two layout classes (wall, floor) in the class set, or
// 0xFFFFFFFF when the set lacks one.
layout(constant_id = 6) const uint LAYOUT_CLASS_A = 0xFFFFFFFFu;
layout(constant_id = 7) const uint LAYOUT_CLASS_B = 0xFFFFFFFFu;
const uint PIXEL_WORDS = 1u + (CLASS_COUNT + 3u) / 4u;
const uint NO_PIXEL = 0xFFFFFFFFu;
// Word 0 of a pixel without information (engine/fusion/semantic_fusion.cpp).
const uint NO_INFORMATION = 0xFFFF0000u;
const float INV_255 = 1.0 / 255.0;
const float INV_65535 = 1.0 / 65535.0;

layout(std430, set = 0, binding = 5) readonly buffer Pixels { uint pixels[]; };
layout(std430, set = 0, binding = 6) readonly buffer Work { uint work_entries[]; };
layout(std430, set = 0, binding = 7) readonly buffer Slots { SlotRecord slots[]; };
layout(push_constant) uniform Push {
  uint count;
  float band;  // metres, at most the truncation
} pc;

// The pixel of the voxel at global coordinate g, or NO_PIXEL when it does
// not see valid depth within the semantic band (the same projection as
// integrate_tsdf.comp).
uint voxel_pixel(ivec3 g) {
  precise vec3 p = vec3(g) * frame.voxel_size;
  vec3 c = transform_point(frame.world_to_camera, p);
  if (c.z <= 0.0) return NO_PIXEL;
  precise float inv_z = 1.0 / c.z;
  precise float u = frame.fx * (c.x * inv_z) + frame.cx;
  precise float v = frame.fy * (c.y * inv_z) + frame.cy;
  precise float ur = floor(u + 0.5);
  precise float vr = floor(v + 0.5);
  if (ur < 0.0 || vr < 0.0 || ur >= float(frame.width) || vr >= float(frame.height)) return NO_PIXEL;
  uint ui = uint(ur);
  uint vi = uint(vr);
  precise float d = float(raw_depth_at(ui, vi)) * frame.depth_unit;
  if (d < frame.depth_min || d > frame.depth_max) return NO_PIXEL;
  precise float sdf = d - c.z;
  if (abs(sdf) > pc.band) return NO_PIXEL;
  return vi * frame.width + ui;
}

// Word `word` of the record of `pixel`; NO_PIXEL reads pixel 0 instead
// (its value is then multiplied by zero): a plain load, not one under a
// condition, which lavapipe runs lane by lane.
uint pixel_word(uint pixel, uint word) { return pixels[(pixel == NO_PIXEL ? 0u : pixel) * PIXEL_WORDS + word]; }

bool is_layout(uint c) { return c == LAYOUT_CLASS_A || c == LAYOUT_CLASS_B; }

// The blend of eq. 1 in 16-bit fixed point as q' = a q + b byte, with
// a = W_old / (W_old + w) and b = (w / (W_old + w)) * 65535 / 255 per voxel
// and weight group: two divisions a voxel instead of one per class. A voxel
// the frame leaves alone has a = 1, b = 0, which keeps q exactly; a stale
// one a = 0.
struct BlendFactors {
  vec4 a, b;
};

BlendFactors blend_factors(vec4 w_old, vec4 w, bvec4 seen, bool stale) {
  precise vec4 denominator = w_old + w;
  bvec4 update = bvec4(uvec4(seen) & uvec4(greaterThan(denominator, vec4(0.0))));
  vec4 inv = 1.0 / max(denominator, vec4(1e-30));
  BlendFactors f;
  f.a = stale ? vec4(0.0) : mix(vec4(1.0), w_old * inv, update);
  f.b = mix(vec4(0.0), w * inv * (65535.0 / 255.0), update);
  return f;
}

// One class (the 16-bit half at `shift` of the state words) of 4 voxels.
uvec4 blend_class(uvec4 state, uint shift, uvec4 input_bytes, BlendFactors f) {
  vec4 q_old = vec4((state >> shift) & 0xFFFFu);
  vec4 c = vec4(input_bytes & 0xFFu);
  uvec4 q = uvec4(roundEven(clamp(f.a * q_old + f.b * c, 0.0, 65535.0)));
  return (state & ~(uvec4(0xFFFFu) << shift)) | (q << shift);
}

vec4 unorm16_low(uvec4 w) { return vec4(w & 0xFFFFu) * INV_65535; }
vec4 unorm16_high(uvec4 w) { return vec4(w >> 16) * INV_65535; }

void main() {
  uint item = flat_workgroup_index();
  if (item >= pc.count) return;
  uint e = work_entries[item];
  // Blocks the collector freed after this frame's integration are skipped;
  // a later block in the slot starts over (its generation differs).
  uint64_t key = hash_entries[e].key;
  uint slot = hash_entries[e].slot;
  if (!is_block_key(key) || slot == SLOT_UNASSIGNED || slots[slot].live == 0u) return;
  uint generation = slots[slot].generation;
  ivec3 block = unpack_block_key(key);

  uint row = gl_LocalInvocationID.x;
  bool stale = load_voxel_word(slot, SEM_HEADER, row) != generation;

  ivec3 g = block * 8 + ivec3(0, int(row & 7u), int(row >> 3));
  uvec4 pa = uvec4(voxel_pixel(g + ivec3(0, 0, 0)), voxel_pixel(g + ivec3(1, 0, 0)), voxel_pixel(g + ivec3(2, 0, 0)),
                   voxel_pixel(g + ivec3(3, 0, 0)));
  uvec4 pb = uvec4(voxel_pixel(g + ivec3(4, 0, 0)), voxel_pixel(g + ivec3(5, 0, 0)), voxel_pixel(g + ivec3(6, 0, 0)),
                   voxel_pixel(g + ivec3(7, 0, 0)));
  // Rows that see nothing keep their state (unless it is stale and must be
  // reset) and skip the rest: a loop that runs once or never, not an if,
  // since lavapipe runs an if's body for all lanes but leaves a loop once
  // no lane is in it.
  bool row_works = stale || any(notEqual(pa, uvec4(NO_PIXEL))) || any(notEqual(pb, uvec4(NO_PIXEL)));
  for (bool pending = row_works; pending; pending = false) {
    uvec4 wa = uvec4(pixel_word(pa.x, 0u), pixel_word(pa.y, 0u), pixel_word(pa.z, 0u), pixel_word(pa.w, 0u));
    uvec4 wb = uvec4(pixel_word(pb.x, 0u), pixel_word(pb.y, 0u), pixel_word(pb.z, 0u), pixel_word(pb.w, 0u));
    // Seen: valid depth within the band, and a pixel that says something.
    bvec4 seen_a = bvec4(uvec4(notEqual(pa, uvec4(NO_PIXEL))) & uvec4(notEqual(wa, uvec4(NO_INFORMATION))));
    bvec4 seen_b = bvec4(uvec4(notEqual(pb, uvec4(NO_PIXEL))) & uvec4(notEqual(wb, uvec4(NO_INFORMATION))));
    vec4 w_other_a = unorm16_low(wa), w_other_b = unorm16_low(wb);
    vec4 w_layout_a = unorm16_high(wa), w_layout_b = unorm16_high(wb);

    uint q = 2u * row;
    vec4 old_other_a = uintBitsToFloat(load_semantic_quad(slot, SEM_W_OTHER + q));
    vec4 old_other_b = uintBitsToFloat(load_semantic_quad(slot, SEM_W_OTHER + q + 1u));
    vec4 old_layout_a = uintBitsToFloat(load_semantic_quad(slot, SEM_W_LAYOUT + q));
    vec4 old_layout_b = uintBitsToFloat(load_semantic_quad(slot, SEM_W_LAYOUT + q + 1u));
    vec4 count_a = uintBitsToFloat(load_semantic_quad(slot, SEM_COUNT + q));
    vec4 count_b = uintBitsToFloat(load_semantic_quad(slot, SEM_COUNT + q + 1u));
    if (stale) {
      old_other_a = old_other_b = old_layout_a = old_layout_b = count_a = count_b = vec4(0.0);
    }
    BlendFactors other_a = blend_factors(old_other_a, w_other_a, seen_a, stale);
    BlendFactors other_b = blend_factors(old_other_b, w_other_b, seen_b, stale);
    BlendFactors layout_a = blend_factors(old_layout_a, w_layout_a, seen_a, stale);
    BlendFactors layout_b = blend_factors(old_layout_b, w_layout_b, seen_b, stale);

    // Four classes per input word: pairs 2k (bytes 0, 1) and 2k + 1 (bytes 2, 3).
    for (uint k = 0u; k < (CLASS_COUNT + 3u) / 4u; ++k) {
      uvec4 in_a = uvec4(pixel_word(pa.x, 1u + k), pixel_word(pa.y, 1u + k), pixel_word(pa.z, 1u + k),
                         pixel_word(pa.w, 1u + k));
      uvec4 in_b = uvec4(pixel_word(pb.x, 1u + k), pixel_word(pb.y, 1u + k), pixel_word(pb.z, 1u + k),
                         pixel_word(pb.w, 1u + k));
      for (uint half_word = 0u; half_word < 2u; ++half_word) {
        uint pair = 2u * k + half_word;
        if (pair >= CLASS_PAIRS) break;
        uint c0 = 2u * pair, c1 = c0 + 1u;
        uint field = SEM_CLASSES + 128u * pair + q;
        uvec4 sa = load_semantic_quad(slot, field);
        uvec4 sb = load_semantic_quad(slot, field + 1u);
        uvec4 bytes_a = in_a >> (16u * half_word), bytes_b = in_b >> (16u * half_word);
        sa = blend_class(sa, 0u, bytes_a, is_layout(c0) ? layout_a : other_a);
        sb = blend_class(sb, 0u, bytes_b, is_layout(c0) ? layout_b : other_b);
        if (c1 < CLASS_COUNT) {
          sa = blend_class(sa, 16u, bytes_a >> 8u, is_layout(c1) ? layout_a : other_a);
          sb = blend_class(sb, 16u, bytes_b >> 8u, is_layout(c1) ? layout_b : other_b);
        }
        store_semantic_quad(slot, field, sa);
        store_semantic_quad(slot, field + 1u, sb);
      }
    }

    precise vec4 new_other_a = old_other_a + w_other_a, new_other_b = old_other_b + w_other_b;
    precise vec4 new_layout_a = old_layout_a + w_layout_a, new_layout_b = old_layout_b + w_layout_b;
    store_semantic_quad(slot, SEM_W_OTHER + q, floatBitsToUint(mix(old_other_a, new_other_a, seen_a)));
    store_semantic_quad(slot, SEM_W_OTHER + q + 1u, floatBitsToUint(mix(old_other_b, new_other_b, seen_b)));
    store_semantic_quad(slot, SEM_W_LAYOUT + q, floatBitsToUint(mix(old_layout_a, new_layout_a, seen_a)));
    store_semantic_quad(slot, SEM_W_LAYOUT + q + 1u, floatBitsToUint(mix(old_layout_b, new_layout_b, seen_b)));
    store_semantic_quad(slot, SEM_COUNT + q, floatBitsToUint(count_a + vec4(seen_a)));
    store_semantic_quad(slot, SEM_COUNT + q + 1u, floatBitsToUint(count_b + vec4(seen_b)));
    store_voxel_word(slot, SEM_HEADER, row, generation);
  }
}
