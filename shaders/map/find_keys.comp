#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Batch lookup: slot_out[i] is the slot of key i, SLOT_UNASSIGNED if absent.
#define BLOCK_HASH_BINDING 0
#define BLOCK_HASH_READONLY
#include "common/block_hash.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer Keys { ivec4 keys[]; };
layout(std430, set = 0, binding = 2) writeonly buffer SlotOut { uint slot_out[]; };
layout(push_constant) uniform Push { uint count; uint capacity; } pc;

void main() {
  uint i = flat_invocation_index();
  if (i >= pc.count) return;
  ivec3 c = keys[i].xyz;
  int e = block_coord_in_range(c) ? hash_find(c, pc.capacity) : -1;
  slot_out[i] = e < 0 ? SLOT_UNASSIGNED : hash_entries[e].slot;
}
