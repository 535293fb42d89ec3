// Semantic fusion of one x-row of 8 voxels (seed 002, eq. 1-4), run by the
// TSDF integration pass (shaders/fusion/integrate_tsdf_semantics.comp) on
// the pixels its projection found: each voxel within the semantic band of
// its pixel's depth (|d - z| <= band, at most the truncation band: the
// voxels at the pixel's surface) folds that pixel's class-confidence vector
// into its own as a running average weighted by the pixel's reliability
// W_F = W^D(depth) * W^B (W^B only for the layout classes):
//   C_t = (W_{t-1} C_{t-1} + W_F c) / (W_{t-1} + W_F),  W_t = W_{t-1} + W_F.
// Two quads of 4 voxels, vector arithmetic. Every row carries the slot
// generation its state belongs to; a row whose generation is not its
// slot's (a new block, or a freed slot given to another block) starts from
// zero. Rows need nothing from each other: no barrier, no shared memory
// (on lavapipe a workgroup barrier costs about 20 us a workgroup).
//
// Pixel records (engine/fusion/semantic_fusion.cpp): word 0 holds W^D (low
// 16 bits) and W^D * W^B (high 16 bits) as 16-bit fixed point; words
// 1 .. ceil(C / 4) hold the confidences as 8-bit fixed point, class c in
// byte c % 4 of word 1 + c / 4.
//
// Before including, define SEMANTIC_PAGES_BINDING and PIXELS_BINDING.

#ifndef SEMANTIC_UPDATE_GLSL
#define SEMANTIC_UPDATE_GLSL

#include "common/semantic_pool.glsl"

// Positions of the two layout classes (wall, floor) in the class set, or
// 0xFFFFFFFF when the set lacks one.
layout(constant_id = 6) const uint LAYOUT_CLASS_A = 0xFFFFFFFFu;
layout(constant_id = 7) const uint LAYOUT_CLASS_B = 0xFFFFFFFFu;
const uint PIXEL_WORDS = 1u + (CLASS_COUNT + 3u) / 4u;
const uint NO_PIXEL = 0xFFFFFFFFu;  // a voxel outside the band
// Word 0 of a pixel without information (engine/fusion/semantic_fusion.cpp).
const uint NO_INFORMATION = 0xFFFF0000u;
const float INV_255 = 1.0 / 255.0;
const float INV_65535 = 1.0 / 65535.0;


layout(std430, set = 0, binding = PIXELS_BINDING) readonly buffer Pixels { uint pixels[]; };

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

// A pair of classes (the two 16-bit halves of the state words) of 4 voxels,
// from the pair's two input bytes at the bottom of `input_bytes`. The blend
// is a convex combination of values in [0, 65535], so only rounding can
// leave the range (min), and it never goes below zero. A class past the
// last (odd class counts) has zero state and zero input, and stays zero.
uvec4 blend_pair(uvec4 state, uvec4 input_bytes, BlendFactors f0, BlendFactors f1) {
  vec4 q0 = f0.a * vec4(state & 0xFFFFu) + f0.b * vec4(input_bytes & 0xFFu);
  vec4 q1 = f1.a * vec4(state >> 16) + f1.b * vec4((input_bytes >> 8) & 0xFFu);
  uvec4 n0 = uvec4(min(q0, vec4(65535.0)) + 0.5);
  uvec4 n1 = uvec4(min(q1, vec4(65535.0)) + 0.5);
  return n0 | (n1 << 16);
}

vec4 unorm16_low(uvec4 w) { return vec4(w & 0xFFFFu) * INV_65535; }
vec4 unorm16_high(uvec4 w) { return vec4(w >> 16) * INV_65535; }

// Row `row` of the block in `slot` (generation `generation`), whose voxels
// x = 0..3 see pixels pa and x = 4..7 pixels pb (NO_PIXEL: outside the band).
void update_semantic_row(uint slot, uint generation, uint row, uvec4 pa, uvec4 pb) {
  bool stale = load_semantic_word(slot, SEM_HEADER, row) != generation;
  // Rows that see nothing keep their state (unless it is stale and must be
  // reset) and skip the rest: a loop that runs once or never, not an if,
  // since lavapipe runs an if's body for all lanes but leaves a loop once
  // no lane is in it.
  bool row_sees = any(notEqual(pa, uvec4(NO_PIXEL))) || any(notEqual(pb, uvec4(NO_PIXEL)));
  // A stale row that sees nothing (a new block's rows beyond the band, the
  // common case) only needs its state zeroed.
  for (bool pending = stale && !row_sees; pending; pending = false) {
    uint q = 2u * row;
    for (uint f = 0u; f < 3u + CLASS_PAIRS; ++f) {
      uint field = f < 3u ? SEM_W_OTHER + 128u * f : SEM_CLASSES + 128u * (f - 3u);
      store_semantic_quad(slot, field + q, uvec4(0u));
      store_semantic_quad(slot, field + q + 1u, uvec4(0u));
    }
    store_semantic_word(slot, SEM_HEADER, row, generation);
  }
  for (bool pending = row_sees; pending; pending = false) {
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
        sa = blend_pair(sa, bytes_a, is_layout(c0) ? layout_a : other_a, is_layout(c1) ? layout_a : other_a);
        sb = blend_pair(sb, bytes_b, is_layout(c0) ? layout_b : other_b, is_layout(c1) ? layout_b : other_b);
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
    store_semantic_word(slot, SEM_HEADER, row, generation);
  }
}

#endif  // SEMANTIC_UPDATE_GLSL
