#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Lattice build, step 2, one invocation per point: the hash entries of the
// point's simplex vertices become lattice indices (numbered in step 1, so
// visible now), and every lattice point counts the points that splat onto
// it (the sizes of its splat list).

#define LATTICE_PARAMS_BINDING 0
#define LATTICE_KEYS_BINDING 1
#define LATTICE_VALUES_BINDING 2
#include "crf/lattice.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 3) buffer SliceIndex0 { uvec4 slice_index0[]; };
layout(std430, binding = 4) buffer SliceIndex1 { uvec4 slice_index1[]; };
layout(std430, binding = 5) buffer Counts { uint counts[]; };

uvec4 resolve(uvec4 entries) {
  uvec4 dense;
  for (int r = 0; r < 4; ++r) {
    uint e = entries[r];
    uint l = e == LATTICE_NONE ? LATTICE_NONE : hash_value(e == LATTICE_NONE ? 0u : e);
    dense[r] = l < lattice.info.z ? l : LATTICE_NONE;
    if (dense[r] != LATTICE_NONE) atomicAdd(counts[dense[r]], 1u);
  }
  return dense;
}

void main() {
  uint p = flat_invocation_index();
  if (p >= lattice.info.x) return;
  slice_index0[p] = resolve(slice_index0[p]);
  if (DIMS >= 4u) slice_index1[p] = resolve(slice_index1[p]);
}
