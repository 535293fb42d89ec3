#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Gives pending entry i the slot free_slots[free_count - 1 - i]: the host made
// sure enough are free. finish_assign then shortens the free list.
#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 4
#include "common/map_state.glsl"

struct SlotRecord { ivec3 coord; uint live; };

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer Pending { uint pending[]; };
layout(std430, set = 0, binding = 2) readonly buffer FreeSlots { uint free_slots[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Slots { SlotRecord slots[]; };
layout(push_constant) uniform Push { uint count; } pc;

void main() {
  uint i = flat_invocation_index();
  if (i >= pc.count) return;
  uint e = pending[i];
  uint slot = free_slots[uint(counters.free_count) - 1u - i];
  hash_entries[e].slot = slot;
  slots[slot] = SlotRecord(unpack_block_key(hash_entries[e].key), 1u);
}
