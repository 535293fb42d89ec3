#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Gives pending entries slots from the top of the free list: entry
// first + i gets free_slots[free_top - 1 - i]. In the per-frame path the
// range and the top come from plan_assign through the counters; in the
// host-driven path (setup, repairs) from the push constants, and
// finish_assign shortens the free list afterwards.
#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 4
#include "common/map_state.glsl"


layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer Pending { uint pending[]; };
layout(std430, set = 0, binding = 2) readonly buffer FreeSlots { uint free_slots[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Slots { SlotRecord slots[]; };
layout(push_constant) uniform Push {
  uint first;
  uint count;
  int free_top;
  uint from_counters;  // 1: count and free_top from plan_assign
} pc;

void main() {
  uint i = flat_invocation_index();
  uint count = pc.from_counters != 0u ? counters.assigned_count : pc.count;
  int free_top = pc.from_counters != 0u ? counters.free_before : pc.free_top;
  if (i >= count) return;
  uint e = pending[pc.first + i];
  uint slot = free_slots[uint(free_top) - 1u - i];
  hash_entries[e].slot = slot;
  // A fresh generation tells stages that keep their own per-block state
  // (semantic fusion) that the slot holds a new block.
  uint generation = atomicAdd(counters.assignments, 1u) + 1u;
  slots[slot] = SlotRecord(unpack_block_key(hash_entries[e].key), 1u, 0u, 0u, generation, 0u);
}
