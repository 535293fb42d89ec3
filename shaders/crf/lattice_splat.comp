#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Splat, one invocation per lattice point: the sum over its splat list of
// weight * value, gathered (no float atomics). The sum is kept in 64-bit
// fixed point (2^-32 units; the weights and marginals lie in [0, 1]) so the
// result does not depend on the list's order, which atomics chose.
#include "crf/groups.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 1) readonly buffer SplatList { uvec2 splat_list[]; };
DECLARE_GROUPS(Values, q, 2, readonly)
DECLARE_GROUPS(Lattice, v, 6, writeonly)

layout(push_constant) uniform Push { uint lattice_points; } pc;

const float FIXED_ONE = 4294967296.0;

void main() {
  uint l = flat_invocation_index();
  if (l >= pc.lattice_points) return;
  uint begin = offsets[l], end = offsets[l + 1u];
  i64vec4 a0 = i64vec4(0), a1 = i64vec4(0), a2 = i64vec4(0), a3 = i64vec4(0);
  for (uint e = begin; e < end; ++e) {
    uvec2 entry = splat_list[e];
    float w = uintBitsToFloat(entry.y) * FIXED_ONE;
    a0 += i64vec4(q0[entry.x] * w + 0.5);
    if (GROUPS > 1u) a1 += i64vec4(q1[entry.x] * w + 0.5);
    if (GROUPS > 2u) a2 += i64vec4(q2[entry.x] * w + 0.5);
    if (GROUPS > 3u) a3 += i64vec4(q3[entry.x] * w + 0.5);
  }
  const float unit = 1.0 / FIXED_ONE;
  v0[l] = vec4(a0) * unit;
  if (GROUPS > 1u) v1[l] = vec4(a1) * unit;
  if (GROUPS > 2u) v2[l] = vec4(a2) * unit;
  if (GROUPS > 3u) v3[l] = vec4(a3) * unit;
}
