#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Garbage collection: a block whose every voxel is unobserved or at the
// truncation limit (|tsdf| = 1) holds no surface. Its voxels are cleared,
// its hash entry becomes a tombstone and its slot returns to the free list.
// One workgroup per pool slot; free slots leave at once.

#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define VOXEL_PAGE_TABLE_BINDING 1
#include "common/voxel_pool.glsl"
#define MAP_COUNTERS_BINDING 2
#include "common/map_state.glsl"

struct SlotRecord { ivec3 coord; uint live; };

layout(local_size_x = 8, local_size_y = 8) in;
layout(std430, set = 0, binding = 3) buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 4) writeonly buffer FreeSlots { uint free_slots[]; };
layout(push_constant) uniform Push {
  uint slot_count;
  uint table_capacity;
} pc;

shared uint holds_surface;

void main() {
  uint slot = flat_workgroup_index();
  if (slot >= pc.slot_count) return;
  SlotRecord record = slots[slot];
  if (record.live == 0u) return;  // uniform across the workgroup

  if (gl_LocalInvocationIndex == 0u) holds_surface = 0u;
  barrier();
  VoxelPage page = voxel_page(slot);
  bool any = false;
  for (uint z = 0u; z < BLOCK_SIDE; ++z) {
    Voxel v = page.voxels[voxel_index_in_page(slot, local_voxel_index(uvec3(gl_LocalInvocationID.xy, z)))];
    if (v.weight > 0.0 && abs(v.tsdf) < 1.0) any = true;
  }
  if (any) atomicOr(holds_surface, 1u);
  barrier();
  if (holds_surface != 0u) return;

  for (uint z = 0u; z < BLOCK_SIDE; ++z) {
    page.voxels[voxel_index_in_page(slot, local_voxel_index(uvec3(gl_LocalInvocationID.xy, z)))] = Voxel(0.0, 0.0, 0u);
  }
  if (gl_LocalInvocationIndex == 0u) {
    int e = hash_find(record.coord, pc.table_capacity);
    if (e >= 0) hash_erase_entry(uint(e));
    slots[slot].live = 0u;
    int top = atomicAdd(counters.free_count, 1);
    free_slots[top] = slot;
    atomicAdd(counters.freed_count, 1u);
  }
}
