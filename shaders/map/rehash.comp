#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Reinserts every live key of the old table into a new, larger one. Keys are
// unique, so each insert claims a fresh entry. Entries still waiting for a
// slot go back on the pending list.
#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 3
#include "common/map_state.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer OldTable { HashEntry old_entries[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Pending { uint pending[]; };
layout(push_constant) uniform Push { uint old_capacity; uint new_capacity; } pc;

void main() {
  uint i = flat_invocation_index();
  if (i >= pc.old_capacity) return;
  HashEntry old = old_entries[i];
  if (!is_block_key(old.key)) return;
  bool inserted;
  int e = hash_insert(unpack_block_key(old.key), pc.new_capacity, inserted);
  if (e < 0) {
    atomicAdd(counters.probe_overflows, 1u);
    return;
  }
  hash_entries[e].slot = old.slot;
  hash_entries[e].stamp = old.stamp;
  if (old.slot == SLOT_UNASSIGNED) {
    uint n = atomicAdd(counters.new_count, 1u);
    pending[n] = uint(e);
  }
}
