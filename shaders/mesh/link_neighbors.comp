#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// For every block being meshed, the list index of each of its 26 neighbours
// (and itself), or NO_BLOCK: one hash lookup per (block, offset).
#define BLOCK_HASH_BINDING 0
#define BLOCK_HASH_READONLY
#include "common/block_hash.glsl"

struct MeshBlock { ivec3 coord; uint slot; };
const uint NO_BLOCK = 0xFFFFFFFFu;

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer MeshBlocks { MeshBlock mesh_blocks[]; };
layout(std430, set = 0, binding = 2) readonly buffer SlotToMesh { uint mesh_index_of_slot[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Neighbors { uint neighbors[]; };
layout(push_constant) uniform Push { uint block_count; uint table_capacity; } pc;

void main() {
  uint i = flat_invocation_index();
  if (i >= pc.block_count * 27u) return;
  uint b = i / 27u;
  uint j = i % 27u;
  ivec3 d = ivec3(int(j % 3u) - 1, int((j / 3u) % 3u) - 1, int(j / 9u) - 1);
  ivec3 c = mesh_blocks[b].coord + d;
  uint result = NO_BLOCK;
  if (block_coord_in_range(c)) {
    int e = hash_find(c, pc.table_capacity);
    if (e >= 0) {
      uint slot = hash_entries[e].slot;
      if (slot != SLOT_UNASSIGNED) result = mesh_index_of_slot[slot];
    }
  }
  neighbors[i] = result;
}
