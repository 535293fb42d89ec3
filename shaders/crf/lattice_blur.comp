#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Blur along one lattice direction, one invocation per lattice point:
// out = in + (in[n1] + in[n2]) / 2, an absent neighbour counting as zero.
// Branch-free: an absent neighbour reads the point itself with weight 0.
#include "crf/groups.glsl"

layout(local_size_x = 64) in;

const uint LATTICE_NONE = 0xFFFFFFFFu;

layout(std430, binding = 0) readonly buffer Neighbors { uvec2 neighbors[]; };
DECLARE_GROUPS(Input, a, 1, readonly)
DECLARE_GROUPS(Output, b, 5, writeonly)

layout(push_constant) uniform Push { uint lattice_points; } pc;

void main() {
  uint l = flat_invocation_index();
  if (l >= pc.lattice_points) return;
  uvec2 n = neighbors[l];
  bool h1 = n.x != LATTICE_NONE, h2 = n.y != LATTICE_NONE;
  uint i1 = h1 ? n.x : l, i2 = h2 ? n.y : l;
  float f1 = h1 ? 1.0 : 0.0, f2 = h2 ? 1.0 : 0.0;
  b0[l] = a0[l] + 0.5 * (f1 * a0[i1] + f2 * a0[i2]);
  if (GROUPS > 1u) b1[l] = a1[l] + 0.5 * (f1 * a1[i1] + f2 * a1[i2]);
  if (GROUPS > 2u) b2[l] = a2[l] + 0.5 * (f1 * a2[i1] + f2 * a2[i2]);
  if (GROUPS > 3u) b3[l] = a3[l] + 0.5 * (f1 * a3[i1] + f2 * a3[i2]);
}
