#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Mean field, step 2 of the update, one invocation per point: the new
// marginals Q = exp(logit - largest) / sum from the softmax state, as
// float16 pairs, which the next iteration's splats and slices fetch, and
// (WRITE_MARGINALS, after the last iteration) as floats. The host binds
// the float marginals to the logits' own buffers: each invocation fetches
// its point's logits before it writes them over.
#include "crf/groups.glsl"

layout(constant_id = 2) const bool WRITE_MARGINALS = true;

layout(local_size_x = 64) in;

// The logits and the state as texels (faster to fetch on lavapipe).
layout(set = 0, binding = 0) uniform samplerBuffer m0;
layout(set = 0, binding = 1) uniform samplerBuffer m1;
layout(set = 0, binding = 2) uniform samplerBuffer m2;
layout(set = 0, binding = 3) uniform samplerBuffer m3;
layout(set = 0, binding = 4) uniform samplerBuffer m4;
layout(set = 0, binding = 5) uniform samplerBuffer m5;
DECLARE_GROUPS(Marginals, q, 6, writeonly)
layout(set = 0, binding = 12) uniform samplerBuffer state;  // R32G32_SFLOAT
layout(std430, binding = 13) writeonly buffer Pairs { uvec4 h[]; };  // pair_texel order

layout(push_constant) uniform Push { uint points; } pc;

vec2 st;
float inv;

vec4 marginal(vec4 logit) { return exp(logit - st.x) * inv; }

void main() {
  uint p = flat_invocation_index();
  if (p >= pc.points) return;
  int at = int(p);
  st = texelFetch(state, at).xy;
  inv = 1.0 / st.y;
  vec4 zero = vec4(0.0);
  vec4 r0 = marginal(texelFetch(m0, at)), r1 = GROUPS > 1u ? marginal(texelFetch(m1, at)) : zero;
  if (WRITE_MARGINALS) q0[p] = r0;
  if (WRITE_MARGINALS && GROUPS > 1u) q1[p] = r1;
  h[pair_texel(p, 0u)] = pack_pair(r0, r1);
  if (GROUPS > 2u) {
    vec4 r2 = marginal(texelFetch(m2, at)), r3 = GROUPS > 3u ? marginal(texelFetch(m3, at)) : zero;
    if (WRITE_MARGINALS) q2[p] = r2;
    if (WRITE_MARGINALS && GROUPS > 3u) q3[p] = r3;
    h[pair_texel(p, 1u)] = pack_pair(r2, r3);
  }
  if (GROUPS > 4u) {
    vec4 r4 = marginal(texelFetch(m4, at)), r5 = GROUPS > 5u ? marginal(texelFetch(m5, at)) : zero;
    if (WRITE_MARGINALS) q4[p] = r4;
    if (WRITE_MARGINALS && GROUPS > 5u) q5[p] = r5;
    h[pair_texel(p, 2u)] = pack_pair(r4, r5);
  }
}
