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
#include "crf/groups.glsl"

layout(constant_id = 0) const uint DIMS = 3u;
layout(constant_id = 2) const uint TARGETS = 0u;
layout(constant_id = 3) const bool ACCUMULATE = false;
layout(local_size_x = 64) in;

const uint LATTICE_NONE = 0xFFFFFFFFu;

layout(std430, binding = 0) readonly buffer SliceIndex0 { uvec4 slice_index0[]; };
layout(std430, binding = 1) readonly buffer SliceIndex1 { uvec4 slice_index1[]; };
layout(std430, binding = 2) readonly buffer SliceWeight0 { vec4 slice_weight0[]; };
layout(std430, binding = 3) readonly buffer SliceWeight1 { vec4 slice_weight1[]; };
layout(std430, binding = 4) readonly buffer TargetIndex1 { uvec4 target_index1[]; };
layout(std430, binding = 5) readonly buffer TargetIndex2 { uvec4 target_index2[]; };
layout(std430, binding = 6) readonly buffer TargetIndex3 { uvec4 target_index3[]; };
layout(std430, binding = 7) readonly buffer TargetWeight { vec4 target_weight[]; };
layout(std430, binding = 8) readonly buffer SelfWeight { float self_weight[]; };
DECLARE_LATTICE_TEXELS(v, 9)
DECLARE_GROUPS(Values, q, 12, readonly)
DECLARE_GROUPS(Messages, m, 18, )

layout(push_constant) uniform Push {
  uint points;
  float kernel_weight;  // w_k
  float gain;           // lattice_gain(d) * 2^(d+1) (the blur is halved)
} pc;

vec4 s0 = vec4(0.0), s1 = vec4(0.0), s2 = vec4(0.0), s3 = vec4(0.0), s4 = vec4(0.0), s5 = vec4(0.0);

void gather(uvec4 index, vec4 weight) {
  for (int r = 0; r < 4; ++r) {
    bool valid = index[r] != LATTICE_NONE;
    int i = valid ? int(index[r]) : 0;
    float w = valid ? weight[r] : 0.0;
    uvec4 x0 = texelFetch(v0, i);
    s0 += w * unpack_first(x0);
    if (GROUPS > 1u) s1 += w * unpack_second(x0);
    if (LATTICE_GROUPS > 1u) {
      uvec4 x1 = texelFetch(v1, i);
      s2 += w * unpack_first(x1);
      if (GROUPS > 3u) s3 += w * unpack_second(x1);
    }
    if (LATTICE_GROUPS > 2u) {
      uvec4 x2 = texelFetch(v2, i);
      s4 += w * unpack_first(x2);
      if (GROUPS > 5u) s5 += w * unpack_second(x2);
    }
  }
}

float k, self_k;

vec4 message(vec4 s, vec4 q) { return k * s - self_k * q; }

void main() {
  uint p = flat_invocation_index();
  if (p >= pc.points) return;
  vec4 w0 = slice_weight0[p];
  float own = 1.0;
  if (TARGETS == 0u) {
    gather(slice_index0[p], w0);
    if (DIMS >= 4u) gather(slice_index1[p], slice_weight1[p]);
  } else {
    // d + 1 <= 4 here: one index vector per target.
    vec4 t = target_weight[p];
    own = t.x;
    gather(slice_index0[p], w0 * t.x);
    if (TARGETS > 1u) gather(target_index1[p], w0 * t.y);
    if (TARGETS > 2u) gather(target_index2[p], w0 * t.z);
    if (TARGETS > 3u) gather(target_index3[p], w0 * t.w);
  }
  k = pc.kernel_weight * pc.gain;
  self_k = pc.kernel_weight * self_weight[p] * own;
  vec4 r0 = message(s0, q0[p]);
  m0[p] = ACCUMULATE ? m0[p] + r0 : r0;
  if (GROUPS > 1u) { vec4 r = message(s1, q1[p]); m1[p] = ACCUMULATE ? m1[p] + r : r; }
  if (GROUPS > 2u) { vec4 r = message(s2, q2[p]); m2[p] = ACCUMULATE ? m2[p] + r : r; }
  if (GROUPS > 3u) { vec4 r = message(s3, q3[p]); m3[p] = ACCUMULATE ? m3[p] + r : r; }
  if (GROUPS > 4u) { vec4 r = message(s4, q4[p]); m4[p] = ACCUMULATE ? m4[p] + r : r; }
  if (GROUPS > 5u) { vec4 r = message(s5, q5[p]); m5[p] = ACCUMULATE ? m5[p] + r : r; }
}
