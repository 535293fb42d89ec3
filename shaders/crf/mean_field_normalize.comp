#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Mean field, step 2 of the update, one invocation per point: the new
// marginals Q = exp(logit - largest) / sum from mean_field_logits' state.
#include "crf/groups.glsl"

layout(local_size_x = 64) in;

DECLARE_GROUPS(Logits, m, 0, readonly)
DECLARE_GROUPS(Marginals, q, 6, writeonly)
layout(std430, binding = 12) readonly buffer Softmax { vec2 state[]; };

layout(push_constant) uniform Push { uint points; } pc;

void main() {
  uint p = flat_invocation_index();
  if (p >= pc.points) return;
  vec2 st = state[p];
  float inv = 1.0 / st.y;
  q0[p] = exp(m0[p] - st.x) * inv;
  if (GROUPS > 1u) q1[p] = exp(m1[p] - st.x) * inv;
  if (GROUPS > 2u) q2[p] = exp(m2[p] - st.x) * inv;
  if (GROUPS > 3u) q3[p] = exp(m3[p] - st.x) * inv;
  if (GROUPS > 4u) q4[p] = exp(m4[p] - st.x) * inv;
  if (GROUPS > 5u) q5[p] = exp(m5[p] - st.x) * inv;
}
