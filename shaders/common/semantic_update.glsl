// Semantic fusion of quads of 4 voxels along x (seed 002, eq. 1-4), from
// the pixels the TSDF integration pass's projection found: each voxel
// within the semantic band of its pixel's depth (|d - z| <= band, at most
// the truncation band: the voxels at the pixel's surface) folds that
// pixel's class-confidence vector into its own as a running average
// weighted by the pixel's reliability W_F = W^D(depth) * W^B (W^B only for
// the layout classes):
//   C_t = (W_{t-1} C_{t-1} + W_F c) / (W_{t-1} + W_F),  W_t = W_{t-1} + W_F.
// update_semantic_quad is run by fusion/update_semantics.comp on the quads
// the integration pass listed (common/layer_work.glsl); a quad listed as
// stale (its row held an earlier block's state) starts from zero. Quads
// need nothing from each other: no barrier, no shared memory (on lavapipe
// a workgroup barrier costs about 20 us a workgroup).
//
// Pixel records (engine/fusion/semantic_fusion.cpp), whole two-word texels:
// word 0 holds W^D (low 16 bits) and W^D * W^B (high 16 bits) as 16-bit
// fixed point; words 1 .. ceil(C / 4) hold the confidences as 8-bit fixed
// point, class c in byte c % 4 of word 1 + c / 4; zero words pad.
//
// Before including, define SEMANTIC_POOL_BINDING and PIXELS_BINDING.

#ifndef SEMANTIC_UPDATE_GLSL
#define SEMANTIC_UPDATE_GLSL

#include "common/semantic_pool.glsl"
#include "common/no_pixel.glsl"

// Positions of the two layout classes (wall, floor) in the class set, or
// 0xFFFFFFFF when the set lacks one.
layout(constant_id = 6) const uint WALL_CLASS = 0xFFFFFFFFu;
layout(constant_id = 7) const uint FLOOR_CLASS = 0xFFFFFFFFu;
const uint CLASS_WORDS = (CLASS_COUNT + 3u) / 4u;
const uint PIXEL_TEXELS = (1u + CLASS_WORDS + 1u) / 2u;
// Word 0 of a pixel without information (engine/fusion/semantic_fusion.cpp).
const uint NO_INFORMATION = 0xFFFF0000u;
const float INV_65535 = 1.0 / 65535.0;


// The records as R32G32_UINT texels: lavapipe fetches a texel faster than
// it gathers from a storage buffer, and a record of 6 words (20 classes)
// needs no padding as two-word texels.
layout(set = 0, binding = PIXELS_BINDING) uniform usamplerBuffer pixel_records;

// Texel `t` (words 2t, 2t + 1) of the record of `pixel`; NO_PIXEL reads
// pixel 0 instead (its value is then multiplied by zero): a plain load, not
// one under a condition, which lavapipe runs lane by lane.
uvec2 record_texel(uint pixel, uint t) {
  return texelFetch(pixel_records, int((pixel == NO_PIXEL ? 0u : pixel) * PIXEL_TEXELS + t)).xy;
}

bool is_layout(uint c) { return c == WALL_CLASS || c == FLOOR_CLASS; }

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

// Four voxels of a row, the quad `q` of each field, seeing pixels `p`
// (NO_PIXEL: outside the band). A stale quad starts from zero.
void update_semantic_quad(uint slot, uint q, uvec4 p, bool stale) {
  // The four records' current texels, texel 0 first.
  uvec2 rx = record_texel(p.x, 0u), ry = record_texel(p.y, 0u), rz = record_texel(p.z, 0u), rw = record_texel(p.w, 0u);
  uvec4 w_word = uvec4(rx.x, ry.x, rz.x, rw.x);
  // Seen: valid depth within the band, and a pixel that says something.
  bvec4 seen = bvec4(uvec4(notEqual(p, uvec4(NO_PIXEL))) & uvec4(notEqual(w_word, uvec4(NO_INFORMATION))));
  vec4 w_other = unorm16_low(w_word), w_layout = unorm16_high(w_word);
  vec4 old_other = uintBitsToFloat(load_semantic_quad(slot, semantic_field_quad(SEM_W_OTHER, q)));
  vec4 old_layout = uintBitsToFloat(load_semantic_quad(slot, semantic_field_quad(SEM_W_LAYOUT, q)));
  vec4 count = uintBitsToFloat(load_semantic_quad(slot, semantic_field_quad(SEM_COUNT, q)));
  if (stale) old_other = old_layout = count = vec4(0.0);
  BlendFactors other_f = blend_factors(old_other, w_other, seen, stale);
  BlendFactors layout_f = blend_factors(old_layout, w_layout, seen, stale);
  // Four classes per input word: pairs 2k (bytes 0, 1) and 2k + 1 (bytes 2, 3).
  for (uint k = 0u; k < CLASS_WORDS; ++k) {
    uint word = 1u + k, c = word & 1u;
    if (c == 0u) {  // the same for every lane: on to the next texel
      rx = record_texel(p.x, word >> 1);
      ry = record_texel(p.y, word >> 1);
      rz = record_texel(p.z, word >> 1);
      rw = record_texel(p.w, word >> 1);
    }
    uvec4 in_words = uvec4(rx[c], ry[c], rz[c], rw[c]);
    for (uint half_word = 0u; half_word < 2u; ++half_word) {
      uint pair = 2u * k + half_word;
      if (pair >= CLASS_PAIRS) break;
      uint c0 = 2u * pair, c1 = c0 + 1u;
      uint field = semantic_field_quad(SEM_CLASSES + pair, q);
      uvec4 state = load_semantic_quad(slot, field);
      state = blend_pair(state, in_words >> (16u * half_word), is_layout(c0) ? layout_f : other_f,
                         is_layout(c1) ? layout_f : other_f);
      store_semantic_quad(slot, field, state);
    }
  }
  precise vec4 new_other = old_other + w_other;
  precise vec4 new_layout = old_layout + w_layout;
  store_semantic_quad(slot, semantic_field_quad(SEM_W_OTHER, q), floatBitsToUint(mix(old_other, new_other, seen)));
  store_semantic_quad(slot, semantic_field_quad(SEM_W_LAYOUT, q), floatBitsToUint(mix(old_layout, new_layout, seen)));
  store_semantic_quad(slot, semantic_field_quad(SEM_COUNT, q), floatBitsToUint(count + vec4(seen)));
}

#endif  // SEMANTIC_UPDATE_GLSL
