#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Mean field, step 2 of the update, one invocation per point: the new
// marginals Q = exp(logit - largest) / sum from the softmax state, as
// float16 pairs, which the next iteration's splats and slices fetch, and
// (WRITE_MARGINALS, after the last iteration) as floats.
#include "crf/groups.glsl"

layout(constant_id = 2) const bool WRITE_MARGINALS = true;

layout(local_size_x = 64) in;

DECLARE_GROUPS(Logits, m, 0, readonly)
DECLARE_GROUPS(Marginals, q, 6, writeonly)
layout(std430, binding = 12) readonly buffer Softmax { vec2 state[]; };
DECLARE_LATTICE_GROUPS(Pairs, h, 13, writeonly)

layout(push_constant) uniform Push { uint points; } pc;

vec2 st;
float inv;

vec4 marginal(vec4 logit) { return exp(logit - st.x) * inv; }

void main() {
  uint p = flat_invocation_index();
  if (p >= pc.points) return;
  st = state[p];
  inv = 1.0 / st.y;
  vec4 zero = vec4(0.0);
  vec4 r0 = marginal(m0[p]), r1 = GROUPS > 1u ? marginal(m1[p]) : zero;
  if (WRITE_MARGINALS) q0[p] = r0;
  if (WRITE_MARGINALS && GROUPS > 1u) q1[p] = r1;
  h0[p] = pack_pair(r0, r1);
  if (GROUPS > 2u) {
    vec4 r2 = marginal(m2[p]), r3 = GROUPS > 3u ? marginal(m3[p]) : zero;
    if (WRITE_MARGINALS) q2[p] = r2;
    if (WRITE_MARGINALS && GROUPS > 3u) q3[p] = r3;
    h1[p] = pack_pair(r2, r3);
  }
  if (GROUPS > 4u) {
    vec4 r4 = marginal(m4[p]), r5 = GROUPS > 5u ? marginal(m5[p]) : zero;
    if (WRITE_MARGINALS) q4[p] = r4;
    if (WRITE_MARGINALS && GROUPS > 5u) q5[p] = r5;
    h2[p] = pack_pair(r4, r5);
  }
}
