#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Splat, one invocation per lattice point: the sum over its splat list of
// weight * value, gathered (no float atomics). The sum is kept in 32-bit
// fixed point (2^-16 units; weights and marginals lie in [0, 1] and a list
// holds at most 32,768 entries, so it cannot overflow) and does not depend
// on the list's order, which atomics chose. Stored as float16 pairs.
#include "crf/groups.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 1) readonly buffer SplatList { uvec2 splat_list[]; };
DECLARE_GROUPS(Values, q, 2, readonly)
DECLARE_LATTICE_GROUPS(Lattice, v, 8, writeonly)

layout(push_constant) uniform Push { uint lattice_points; } pc;

const float FIXED_ONE = 65536.0;

void main() {
  uint l = flat_invocation_index();
  if (l >= pc.lattice_points) return;
  uint begin = offsets[l], end = offsets[l + 1u];
  uvec4 a0 = uvec4(0), a1 = uvec4(0), a2 = uvec4(0), a3 = uvec4(0), a4 = uvec4(0), a5 = uvec4(0);
  for (uint e = begin; e < end; ++e) {
    uvec2 entry = splat_list[e];
    float w = uintBitsToFloat(entry.y) * FIXED_ONE;
    a0 += uvec4(max(q0[entry.x] * w + 0.5, 0.0));
    if (GROUPS > 1u) a1 += uvec4(max(q1[entry.x] * w + 0.5, 0.0));
    if (GROUPS > 2u) a2 += uvec4(max(q2[entry.x] * w + 0.5, 0.0));
    if (GROUPS > 3u) a3 += uvec4(max(q3[entry.x] * w + 0.5, 0.0));
    if (GROUPS > 4u) a4 += uvec4(max(q4[entry.x] * w + 0.5, 0.0));
    if (GROUPS > 5u) a5 += uvec4(max(q5[entry.x] * w + 0.5, 0.0));
  }
  const float unit = 1.0 / FIXED_ONE;
  v0[l] = pack_pair(vec4(a0) * unit, vec4(a1) * unit);
  if (LATTICE_GROUPS > 1u) v1[l] = pack_pair(vec4(a2) * unit, vec4(a3) * unit);
  if (LATTICE_GROUPS > 2u) v2[l] = pack_pair(vec4(a4) * unit, vec4(a5) * unit);
}
