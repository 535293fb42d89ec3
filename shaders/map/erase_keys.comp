#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Batch erase: the key becomes a tombstone and its slot returns to the free
// list. Duplicate keys in one batch are fine: one compare-and-swap wins.
#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 4
#include "common/map_state.glsl"


layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer Keys { ivec4 keys[]; };
layout(std430, set = 0, binding = 2) writeonly buffer FreeSlots { uint free_slots[]; };
layout(std430, set = 0, binding = 3) buffer Slots { SlotRecord slots[]; };
layout(push_constant) uniform Push { uint count; uint capacity; } pc;

void main() {
  uint i = flat_invocation_index();
  if (i >= pc.count) return;
  ivec3 c = keys[i].xyz;
  if (!block_coord_in_range(c)) return;
  int e = hash_find(c, pc.capacity);
  if (e < 0) return;
  uint64_t key = pack_block_key(c);
  if (atomicCompSwap(hash_entries[e].key, key, HASH_TOMBSTONE_KEY) != key) return;
  uint slot = hash_entries[e].slot;
  hash_entries[e].slot = SLOT_UNASSIGNED;
  atomicAdd(counters.freed_count, 1u);
  if (slot == SLOT_UNASSIGNED) return;
  slots[slot].live = 0u;
  int top = atomicAdd(counters.free_count, 1);
  free_slots[top] = slot;
}
