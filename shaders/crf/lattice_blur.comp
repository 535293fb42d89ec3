#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Blur along one lattice direction, one invocation per lattice point:
// out = in / 2 + (in[n1] + in[n2]) / 4, an absent neighbour counting as
// zero. (densecrf's [1/2 1 1/2] halved, so float16 values never grow; the
// slice's gain puts back the 2^(d+1).) Branch-free: an absent neighbour
// reads the point itself with weight 0.
#include "crf/groups.glsl"

layout(local_size_x = 64) in;

const uint LATTICE_NONE = 0xFFFFFFFFu;

layout(set = 0, binding = 0) uniform usamplerBuffer neighbors;  // R32G32_UINT
layout(set = 0, binding = 1) uniform usamplerBuffer a;               // pair_texel order
// Lattice points [first, end): a window of the output, one binding.
layout(std430, binding = 2) writeonly buffer Output { uvec4 b[]; };  // the same, from point `first`

layout(push_constant) uniform Push {
  uint end;
  uint first;
} pc;

float f1, f2;

uvec4 blur(uvec4 self, uvec4 x1, uvec4 x2) {
  vec4 lo = 0.5 * unpack_first(self) + 0.25 * (f1 * unpack_first(x1) + f2 * unpack_first(x2));
  vec4 hi = 0.5 * unpack_second(self) + 0.25 * (f1 * unpack_second(x1) + f2 * unpack_second(x2));
  return pack_pair(lo, hi);
}

void main() {
  uint l = pc.first + flat_invocation_index();
  if (l >= pc.end) return;
  uvec2 n = texelFetch(neighbors, int(l)).xy;
  bool h1 = n.x != LATTICE_NONE, h2 = n.y != LATTICE_NONE;
  uint i1 = h1 ? n.x : l, i2 = h2 ? n.y : l;
  f1 = h1 ? 1.0 : 0.0;
  f2 = h2 ? 1.0 : 0.0;
  for (uint g = 0u; g < LATTICE_GROUPS; ++g) {
    b[pair_texel(l - pc.first, g)] =
        blur(texelFetch(a, pair_texel(l, g)), texelFetch(a, pair_texel(i1, g)), texelFetch(a, pair_texel(i2, g)));
  }
}
