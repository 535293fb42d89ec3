#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// The logits of the unary alone, -U, one invocation per point: the first
// marginals softmax(-U), and every iteration's when no kernel has a
// weight. Written into the logit (message) buffers of up to six channel
// groups, with the running softmax state (largest logit, sum of
// exp(logit - largest)) carried across the dispatches that cover all groups.
// (The kernels' own iterations form their logits in lattice_slice.)
#include "crf/groups.glsl"

layout(constant_id = 2) const bool FIRST = true;
layout(local_size_x = 64) in;

DECLARE_GROUPS(Unary, u, 0, readonly)
DECLARE_GROUPS(Logits, m, 6, writeonly)
layout(std430, binding = 12) buffer Softmax { vec2 state[]; };

layout(push_constant) uniform Push { uint points; } pc;

vec2 st;

void add(vec4 x) { st = softmax_add(st, x); }

void main() {
  uint p = flat_invocation_index();
  if (p >= pc.points) return;
  st = FIRST ? vec2(-3.0e38, 0.0) : state[p];
  vec4 x0 = -u0[p];
  m0[p] = x0;
  add(x0);
  if (GROUPS > 1u) { vec4 x = -u1[p]; m1[p] = x; add(x); }
  if (GROUPS > 2u) { vec4 x = -u2[p]; m2[p] = x; add(x); }
  if (GROUPS > 3u) { vec4 x = -u3[p]; m3[p] = x; add(x); }
  if (GROUPS > 4u) { vec4 x = -u4[p]; m4[p] = x; add(x); }
  if (GROUPS > 5u) { vec4 x = -u5[p]; m5[p] = x; add(x); }
  state[p] = st;
}
