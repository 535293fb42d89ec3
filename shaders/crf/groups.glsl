// Channel groups: up to six vec4 groups of class channels per dispatch (24
// classes), one binding per group, named with constant indices and cut at
// GROUPS by a specialisation constant, since lavapipe runs every case of a
// dynamic choice of buffer (docs/lavapipe.md). Lattice values, and the
// marginals the splat gathers, pack two groups into one uvec4 of float16
// (eight channels an access: lavapipe pays per access, not per byte), so
// LATTICE_GROUPS = ceil(GROUPS / 2), a point's pairs side by side.
//
// DECLARE_GROUPS(Name, array, first, qualifier) declares vec4 arrays
// `array0 .. array5` at six consecutive bindings.

#ifndef CRF_GROUPS_GLSL
#define CRF_GROUPS_GLSL

layout(constant_id = 1) const uint GROUPS = 1u;
const uint LATTICE_GROUPS = (GROUPS + 1u) / 2u;

#define DECLARE_GROUPS(Name, array, first, qualifier)                                \
  layout(std430, binding = first) qualifier buffer Name##0 { vec4 array##0[]; };     \
  layout(std430, binding = first + 1) qualifier buffer Name##1 { vec4 array##1[]; }; \
  layout(std430, binding = first + 2) qualifier buffer Name##2 { vec4 array##2[]; }; \
  layout(std430, binding = first + 3) qualifier buffer Name##3 { vec4 array##3[]; }; \
  layout(std430, binding = first + 4) qualifier buffer Name##4 { vec4 array##4[]; }; \
  layout(std430, binding = first + 5) qualifier buffer Name##5 { vec4 array##5[]; };

// A point's or lattice point's values as LATTICE_GROUPS float16 pairs side
// by side (gpu_lattice.h: ChannelPairs, LatticeScratch): pair g of point l
// is uvec4 `l * LATTICE_GROUPS + g`.
int pair_texel(uint l, uint g) { return int(l * LATTICE_GROUPS + g); }

// The running softmax state (largest logit, sum of exp(logit - largest))
// with four more logits folded in: the state the normalisation divides by,
// built group by group without a second pass over the logits.
vec2 softmax_add(vec2 st, vec4 x) {
  float hi = max(max(x.x, x.y), max(x.z, x.w));
  float top = max(st.x, hi);
  vec4 e = exp(x - top);
  return vec2(top, st.y * exp(st.x - top) + (e.x + e.y) + (e.z + e.w));
}

uvec4 pack_pair(vec4 a, vec4 b) {
  return uvec4(packHalf2x16(a.xy), packHalf2x16(a.zw), packHalf2x16(b.xy), packHalf2x16(b.zw));
}
vec4 unpack_first(uvec4 v) { return vec4(unpackHalf2x16(v.x), unpackHalf2x16(v.y)); }
vec4 unpack_second(uvec4 v) { return vec4(unpackHalf2x16(v.z), unpackHalf2x16(v.w)); }

#endif
