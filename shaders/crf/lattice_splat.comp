#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Splat, one invocation per lattice point: the sum over its splat list of
// weight * value, gathered (no float atomics) from the values' float16
// pairs (8 channels a fetch). The sum is kept in 32-bit fixed point (2^-16
// units; weights and marginals lie in [0, 1] and a list holds at most
// 32,768 entries, so it cannot overflow) and does not depend on the list's
// order, which atomics chose. Stored as float16 pairs.
#include "crf/groups.glsl"

layout(local_size_x = 64) in;

// Every input is a texel buffer: lavapipe fetches texels faster than it
// loads from storage buffers.
layout(set = 0, binding = 0) uniform usamplerBuffer offsets;     // R32_UINT
layout(set = 0, binding = 1) uniform usamplerBuffer splat_list;  // R32G32_UINT: point, weight bits
layout(set = 0, binding = 2) uniform usamplerBuffer q;             // the values' pairs, pair_texel order
// Lattice points [first, end), a window of the lattice values (whole
// windows of the splat order, which permutes points only within them).
layout(std430, binding = 3) writeonly buffer Lattice { uvec4 v[]; };  // pair_texel order, from point `first`
// The lattice points in the order invocations take them: windows sorted by
// list length, so that the lanes of a SIMD group loop about as long
// (gpu_lattice.cpp, splat_order).
layout(set = 0, binding = 4) uniform usamplerBuffer order;

layout(push_constant) uniform Push {
  uint end;
  uint first;
} pc;

const float FIXED_ONE = 65536.0;

uvec4 fixed_point(vec4 x, float w) { return uvec4(max(x * w + 0.5, 0.0)); }

void main() {
  uint i = pc.first + flat_invocation_index();
  if (i >= pc.end) return;
  uint l = texelFetch(order, int(i)).x;
  uint w = l - pc.first;  // in the window
  int begin = int(texelFetch(offsets, int(l)).x), end = int(texelFetch(offsets, int(l) + 1).x);
  uvec4 a0 = uvec4(0), a1 = uvec4(0), a2 = uvec4(0), a3 = uvec4(0), a4 = uvec4(0), a5 = uvec4(0);
  for (int e = begin; e < end; ++e) {
    uvec2 entry = texelFetch(splat_list, e).xy;
    uint p = entry.x;
    float w = uintBitsToFloat(entry.y) * FIXED_ONE;
    uvec4 x0 = texelFetch(q, pair_texel(p, 0u));
    a0 += fixed_point(unpack_first(x0), w);
    if (GROUPS > 1u) a1 += fixed_point(unpack_second(x0), w);
    if (LATTICE_GROUPS > 1u) {
      uvec4 x1 = texelFetch(q, pair_texel(p, 1u));
      a2 += fixed_point(unpack_first(x1), w);
      if (GROUPS > 3u) a3 += fixed_point(unpack_second(x1), w);
    }
    if (LATTICE_GROUPS > 2u) {
      uvec4 x2 = texelFetch(q, pair_texel(p, 2u));
      a4 += fixed_point(unpack_first(x2), w);
      if (GROUPS > 5u) a5 += fixed_point(unpack_second(x2), w);
    }
  }
  const float unit = 1.0 / FIXED_ONE;
  v[pair_texel(w, 0u)] = pack_pair(vec4(a0) * unit, vec4(a1) * unit);
  if (LATTICE_GROUPS > 1u) v[pair_texel(w, 1u)] = pack_pair(vec4(a2) * unit, vec4(a3) * unit);
  if (LATTICE_GROUPS > 2u) v[pair_texel(w, 2u)] = pack_pair(vec4(a4) * unit, vec4(a5) * unit);
}
