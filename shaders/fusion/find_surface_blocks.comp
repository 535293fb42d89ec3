#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_vote : require
// Garbage collection, step 1: of the blocks changed since the last
// collection, mark those that hold surface (an observed voxel inside the
// truncation band, |tsdf| < 1) with the current epoch.

#define VOXEL_PAGE_TABLE_BINDING 0
#include "common/voxel_pool.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, set = 0, binding = 2) buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 3) readonly buffer Candidates { uint gc_candidates[]; };
layout(push_constant) uniform Push { uint epoch; } pc;

void main() {
  uint item = flat_workgroup_index();
  if (item >= counters.gc_candidates) return;
  uint slot = gc_candidates[item];
  if (slots[slot].live == 0u) return;
  VoxelPage page = voxel_page(slot);
  bool surface = false;
  for (uint z = 0u; z < BLOCK_SIDE; ++z) {
    Voxel v = page.voxels[voxel_index_in_page(slot, local_voxel_index(uvec3(gl_LocalInvocationID.xy, z)))];
    surface = surface || (v.weight > 0.0 && abs(v.tsdf) < 1.0);
  }
  // One atomic per subgroup that saw surface, not one per invocation.
  if (subgroupAny(surface) && subgroupElect()) atomicMax(slots[slot].surface_epoch, pc.epoch);
}
