#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Float16 pairs of up to six channel groups, one invocation per point:
// pairs k = (groups 2k, 2k + 1) side by side (pair_texel order), the form
// the splat gathers (a missing second group of an odd count packs as zero).
#include "crf/groups.glsl"

layout(local_size_x = 64) in;

DECLARE_GROUPS(Values, q, 0, readonly)
layout(std430, binding = 6) writeonly buffer Pairs { uvec4 h[]; };

layout(push_constant) uniform Push { uint points; } pc;

void main() {
  uint p = flat_invocation_index();
  if (p >= pc.points) return;
  vec4 zero = vec4(0.0);
  h[pair_texel(p, 0u)] = pack_pair(q0[p], GROUPS > 1u ? q1[p] : zero);
  if (LATTICE_GROUPS > 1u) h[pair_texel(p, 1u)] = pack_pair(q2[p], GROUPS > 3u ? q3[p] : zero);
  if (LATTICE_GROUPS > 2u) h[pair_texel(p, 2u)] = pack_pair(q4[p], GROUPS > 5u ? q5[p] : zero);
}
