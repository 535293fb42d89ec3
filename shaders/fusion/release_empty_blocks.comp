#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Garbage collection, step 3: for every candidate block without surface,
// turn its hash entry into a tombstone and return its slot to the free list.
// Then the candidate list starts over (the host moves to the next epoch).

#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 1
#include "common/map_state.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 2) buffer Slots { SlotRecord slots[]; };
layout(std430, set = 0, binding = 3) readonly buffer Candidates { uint gc_candidates[]; };
layout(std430, set = 0, binding = 4) writeonly buffer FreeSlots { uint free_slots[]; };
layout(push_constant) uniform Push { uint epoch; uint table_capacity; } pc;

void main() {
  uint item = flat_invocation_index();
  if (item >= counters.gc_candidates) return;
  uint slot = gc_candidates[item];
  SlotRecord record = slots[slot];
  if (record.live == 0u || record.surface_epoch == pc.epoch) return;
  int e = hash_find(record.coord, pc.table_capacity);
  if (e >= 0) hash_erase_entry(uint(e));
  slots[slot].live = 0u;
  int top = atomicAdd(counters.free_count, 1);
  free_slots[top] = slot;
  atomicAdd(counters.freed_count, 1u);
}
