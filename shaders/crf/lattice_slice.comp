#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Slice, one invocation per point: the blurred lattice values interpolated
// at the point with its barycentric weights, times the gain, less the
// point's own contribution (the lattice's self response times its value:
// the CRF sums over j != i), times the kernel weight, into the messages
// (added to them after the first kernel).
//
// TARGETS = 0: an ordinary kernel. TARGETS = n >= 1: the factored semantic
// kernel, which sums n groups' filters at the point, each weighted by the
// point's table entry T(own group, target) (target 0: its own group).
//
// LOGITS (the last kernel of a mean-field iteration): the messages become
// the logits -U + M, and the running softmax state (largest logit, sum of
// exp(logit - largest)) takes in these groups, as mean_field_logits does;
// FIRST_CHUNK starts the state.
#include "crf/groups.glsl"

layout(constant_id = 0) const uint DIMS = 3u;
layout(constant_id = 2) const uint TARGETS = 0u;
layout(constant_id = 3) const bool ACCUMULATE = false;
layout(constant_id = 4) const bool LOGITS = false;
layout(constant_id = 5) const bool FIRST_CHUNK = true;
layout(local_size_x = 64) in;

const uint LATTICE_NONE = 0xFFFFFFFFu;

// Every input is a texel buffer: lavapipe fetches texels faster than it
// loads from storage buffers.
layout(set = 0, binding = 0) uniform usamplerBuffer slice_index0;
layout(set = 0, binding = 1) uniform usamplerBuffer slice_index1;
layout(set = 0, binding = 2) uniform samplerBuffer slice_weight0;
layout(set = 0, binding = 3) uniform samplerBuffer slice_weight1;
layout(set = 0, binding = 4) uniform usamplerBuffer target_index1;
layout(set = 0, binding = 5) uniform usamplerBuffer target_index2;
layout(set = 0, binding = 6) uniform usamplerBuffer target_index3;
layout(set = 0, binding = 7) uniform samplerBuffer target_weight;
layout(set = 0, binding = 8) uniform samplerBuffer self_weight;
layout(set = 0, binding = 9) uniform usamplerBuffer v;  // blurred lattice values, pair_texel order
layout(set = 0, binding = 10) uniform usamplerBuffer q;  // the points' own marginals, pair_texel order
DECLARE_GROUPS(Messages, m, 11, )
DECLARE_GROUPS(Unary, u, 17, readonly)
layout(std430, binding = 23) buffer Softmax { vec2 state[]; };

layout(push_constant) uniform Push {
  uint points;
  float kernel_weight;  // w_k
  float gain;           // lattice_gain(d) * 2^(d+1) (the blur is halved)
} pc;

vec4 s0 = vec4(0.0), s1 = vec4(0.0), s2 = vec4(0.0), s3 = vec4(0.0), s4 = vec4(0.0), s5 = vec4(0.0);

// The first `slots` simplex vertices of `index` (a constant: the d + 1
// vertices fill 4 + (d - 3) slots, and a slot past them would still cost
// its fetches).
void gather(uvec4 index, vec4 weight, int slots) {
  for (int r = 0; r < slots; ++r) {
    bool valid = index[r] != LATTICE_NONE;
    uint i = valid ? index[r] : 0u;
    float w = valid ? weight[r] : 0.0;
    uvec4 x0 = texelFetch(v, pair_texel(i, 0u));
    s0 += w * unpack_first(x0);
    if (GROUPS > 1u) s1 += w * unpack_second(x0);
    if (LATTICE_GROUPS > 1u) {
      uvec4 x1 = texelFetch(v, pair_texel(i, 1u));
      s2 += w * unpack_first(x1);
      if (GROUPS > 3u) s3 += w * unpack_second(x1);
    }
    if (LATTICE_GROUPS > 2u) {
      uvec4 x2 = texelFetch(v, pair_texel(i, 2u));
      s4 += w * unpack_first(x2);
      if (GROUPS > 5u) s5 += w * unpack_second(x2);
    }
  }
}

float k, self_k;
vec2 st;

vec4 message(vec4 s, vec4 q) { return k * s - self_k * q; }

// Message r of channel group `g` at point p, into the messages (or logits).
void finish(uint g, uint p, vec4 r) {
  vec4 old = vec4(0.0), unary = vec4(0.0);
  switch (g) {
    case 0u: if (ACCUMULATE) old = m0[p]; if (LOGITS) unary = u0[p]; break;
    case 1u: if (ACCUMULATE) old = m1[p]; if (LOGITS) unary = u1[p]; break;
    case 2u: if (ACCUMULATE) old = m2[p]; if (LOGITS) unary = u2[p]; break;
    case 3u: if (ACCUMULATE) old = m3[p]; if (LOGITS) unary = u3[p]; break;
    case 4u: if (ACCUMULATE) old = m4[p]; if (LOGITS) unary = u4[p]; break;
    default: if (ACCUMULATE) old = m5[p]; if (LOGITS) unary = u5[p]; break;
  }
  vec4 x = old + r - unary;
  if (LOGITS) st = softmax_add(st, x);
  switch (g) {
    case 0u: m0[p] = x; break;
    case 1u: m1[p] = x; break;
    case 2u: m2[p] = x; break;
    case 3u: m3[p] = x; break;
    case 4u: m4[p] = x; break;
    default: m5[p] = x; break;
  }
}

void main() {
  uint p = flat_invocation_index();
  if (p >= pc.points) return;
  int at = int(p);
  vec4 w0 = texelFetch(slice_weight0, at);
  float own = 1.0;
  const int first_slots = int(min(DIMS + 1u, 4u));
  if (TARGETS == 0u) {
    gather(texelFetch(slice_index0, at), w0, first_slots);
    if (DIMS >= 4u) gather(texelFetch(slice_index1, at), texelFetch(slice_weight1, at), int(DIMS) - 3);
  } else {
    // d + 1 <= 4 here: one index vector per target.
    vec4 t = texelFetch(target_weight, at);
    own = t.x;
    gather(texelFetch(slice_index0, at), w0 * t.x, first_slots);
    if (TARGETS > 1u) gather(texelFetch(target_index1, at), w0 * t.y, first_slots);
    if (TARGETS > 2u) gather(texelFetch(target_index2, at), w0 * t.z, first_slots);
    if (TARGETS > 3u) gather(texelFetch(target_index3, at), w0 * t.w, first_slots);
  }
  k = pc.kernel_weight * pc.gain;
  self_k = pc.kernel_weight * texelFetch(self_weight, at).x * own;
  if (LOGITS) st = FIRST_CHUNK ? vec2(-3.0e38, 0.0) : state[p];
  // The point's own marginals, as the splat saw them (float16 pairs).
  uvec4 own0 = texelFetch(q, pair_texel(p, 0u));
  finish(0u, p, message(s0, unpack_first(own0)));
  if (GROUPS > 1u) finish(1u, p, message(s1, unpack_second(own0)));
  if (LATTICE_GROUPS > 1u) {
    uvec4 own1 = texelFetch(q, pair_texel(p, 1u));
    finish(2u, p, message(s2, unpack_first(own1)));
    if (GROUPS > 3u) finish(3u, p, message(s3, unpack_second(own1)));
  }
  if (LATTICE_GROUPS > 2u) {
    uvec4 own2 = texelFetch(q, pair_texel(p, 2u));
    finish(4u, p, message(s4, unpack_first(own2)));
    if (GROUPS > 5u) finish(5u, p, message(s5, unpack_second(own2)));
  }
  if (LOGITS) state[p] = st;
}
