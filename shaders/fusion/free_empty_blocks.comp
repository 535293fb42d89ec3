#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Garbage collection, step 2: clear the voxels of every candidate block that
// step 1 did not mark, so its slot can be reused. The decision reads only
// marks made by the previous dispatch; release_empty_blocks does the
// bookkeeping after this one, so no invocation races another's writes.

#define VOXEL_PAGE_TABLE_BINDING 0
#include "common/voxel_pool.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, set = 0, binding = 2) readonly buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 3) readonly buffer Candidates { uint gc_candidates[]; };
layout(push_constant) uniform Push { uint epoch; } pc;

void main() {
  uint item = flat_workgroup_index();
  if (item >= counters.gc_candidates) return;
  uint slot = gc_candidates[item];
  if (slots[slot].live == 0u || slots[slot].surface_epoch == pc.epoch) return;
  VoxelPage page = voxel_page(slot);
  for (uint z = 0u; z < BLOCK_SIDE; ++z) {
    page.voxels[voxel_index_in_page(slot, local_voxel_index(uvec3(gl_LocalInvocationID.xy, z)))] = Voxel(0.0, 0.0, 0u);
  }
}
