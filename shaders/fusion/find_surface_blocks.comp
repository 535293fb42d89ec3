#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_vote : require
// Garbage collection, step 1: of the blocks changed since the last
// collection, mark those that hold surface (an observed voxel inside the
// truncation band, |tsdf| < 1) with the current epoch. One workgroup per
// candidate, one invocation per x-row of the block.

#define VOXEL_POOL_BINDING 0
#define VOXEL_PAGE_BINDING 4
#define VOXEL_TEXELS_BINDING 5
#include "common/voxel_pool.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 2) buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 3) readonly buffer Candidates { uint gc_candidates[]; };
layout(push_constant) uniform Push { uint epoch; } pc;

bool holds_surface(uvec4 words) {
  bvec4 observed = greaterThan(sample_weight(words), vec4(0.0));
  bvec4 in_band = lessThan(abs(sample_tsdf(words)), vec4(1.0));
  return any(bvec4(observed.x && in_band.x, observed.y && in_band.y, observed.z && in_band.z,
                   observed.w && in_band.w));
}

void main() {
  uint item = flat_workgroup_index();
  if (item >= counters.gc_candidates) return;
  uint slot = gc_candidates[item];
  if (slots[slot].live == 0u) return;
  uint q = 2u * gl_LocalInvocationID.x;
  bool surface = holds_surface(load_voxel_quad(slot, FIELD_SAMPLE, q)) ||
                 holds_surface(load_voxel_quad(slot, FIELD_SAMPLE, q + 1u));
  // One atomic per subgroup that saw surface, not one per invocation.
  if (subgroupAny(surface) && subgroupElect()) atomicMax(slots[slot].surface_epoch, pc.epoch);
}
