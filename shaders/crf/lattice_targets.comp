#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Grouped lattices (the semantic kernel, d + 1 <= 4), one invocation per
// point and one dispatch per target t >= 1: the lattice indices of the
// point's simplex in group targets[group, t] (the same coordinates, another
// group), LATTICE_NONE where that group has no such lattice point, so the
// slice reads other groups' filtered values at this point.

#define LATTICE_PARAMS_BINDING 0
#define LATTICE_KEYS_BINDING 1
#define LATTICE_VALUES_BINDING 2
#include "crf/lattice.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 3) readonly buffer LatticeKeys { uint64_t lattice_keys[]; };
layout(std430, binding = 4) readonly buffer Groups { uint groups[]; };
layout(std430, binding = 5) readonly buffer Targets { uint targets[]; };  // per group, 4 groups or LATTICE_NONE
layout(std430, binding = 6) readonly buffer SliceIndex0 { uvec4 slice_index0[]; };
layout(std430, binding = 7) writeonly buffer TargetIndex { uvec4 target_index[]; };

layout(push_constant) uniform Push { uint target; } pc;

void main() {
  uint p = flat_invocation_index();
  if (p >= lattice.info.x) return;
  uint b = targets[groups[p] * 4u + pc.target];
  uvec4 own = slice_index0[p];
  uvec4 found;
  for (int r = 0; r < 4; ++r) {
    bool valid = b != LATTICE_NONE && own[r] != LATTICE_NONE;
    uint64_t key = with_group(lattice_keys[valid ? own[r] : 0u], valid ? b : 0u);
    uint e = valid ? lattice_find(key) : LATTICE_NONE;
    found[r] = e == LATTICE_NONE ? LATTICE_NONE : hash_value(e);
  }
  target_index[p] = found;
}
