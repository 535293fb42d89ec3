#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Lattice build, step 3, one invocation per point: each simplex vertex
// gets the entry (point, barycentric weight) in its lattice point's splat
// list, at the list's offset (the host's exclusive scan of the counts) plus
// a slot taken with an atomic. The slot order varies from run to run; the
// splat sums in fixed point, so the sums do not.
//
// One dispatch per window of lattice points [first, end), whose lists lie
// in the binding, which starts at entry `first_entry` of the lists: the
// lists of a large lattice span more than one binding may.

#define LATTICE_PARAMS_BINDING 0
#include "crf/lattice.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 1) readonly buffer SliceIndex0 { uvec4 slice_index0[]; };
layout(std430, binding = 2) readonly buffer SliceIndex1 { uvec4 slice_index1[]; };
layout(std430, binding = 3) readonly buffer SliceWeight0 { vec4 slice_weight0[]; };
layout(std430, binding = 4) readonly buffer SliceWeight1 { vec4 slice_weight1[]; };
layout(std430, binding = 5) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 6) buffer Cursors { uint cursors[]; };
layout(std430, binding = 7) writeonly buffer SplatList { uvec2 splat_list[]; };

layout(push_constant) uniform Push {
  uint first_lattice_point;
  uint end_lattice_point;
  uint first_entry;
} pc;

void place(uint p, uvec4 dense, vec4 weight) {
  for (int r = 0; r < 4; ++r) {
    // LATTICE_NONE falls outside every window.
    if (dense[r] < pc.first_lattice_point || dense[r] >= pc.end_lattice_point) continue;
    uint at = offsets[dense[r]] + atomicAdd(cursors[dense[r]], 1u);
    splat_list[at - pc.first_entry] = uvec2(p, floatBitsToUint(weight[r]));
  }
}

void main() {
  uint p = flat_invocation_index();
  if (p >= lattice.info.x) return;
  place(p, slice_index0[p], slice_weight0[p]);
  if (DIMS >= 4u) place(p, slice_index1[p], slice_weight1[p]);
}
