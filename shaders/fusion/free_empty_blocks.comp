#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Garbage collection, step 2: clear the voxels of every candidate block that
// step 1 did not mark, so its slot can be reused. The decision reads only
// marks made by the previous dispatch; release_empty_blocks does the
// bookkeeping after this one, so no invocation races another's writes.

#define VOXEL_POOL_BINDING 0
#define VOXEL_PAGE_BINDING 4
#define VOXEL_TEXELS_BINDING 5
#include "common/voxel_pool.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 2) readonly buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 3) readonly buffer Candidates { uint gc_candidates[]; };
layout(push_constant) uniform Push { uint epoch; } pc;

void main() {
  uint item = flat_workgroup_index();
  if (item >= counters.gc_candidates) return;
  uint slot = gc_candidates[item];
  if (slots[slot].live == 0u || slots[slot].surface_epoch == pc.epoch) return;
  // 64 invocations clear the block's 384 quads.
  for (uint q = gl_LocalInvocationID.x; q < BLOCK_QUADS; q += 64u) store_voxel_quad(slot, 0u, q, uvec4(0u));
}
