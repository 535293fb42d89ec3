#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Batch insert of explicit block coordinates; new entries go on the pending
// list for assign_pending. entry_out[i] is the entry of key i, -1 when the
// probe limit was hit, -2 when the coordinate is out of range.
#define BLOCK_HASH_BINDING 0
#include "common/block_hash.glsl"
#define MAP_COUNTERS_BINDING 4
#include "common/map_state.glsl"

layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 1) readonly buffer Keys { ivec4 keys[]; };
layout(std430, set = 0, binding = 2) writeonly buffer EntryOut { int entry_out[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Pending { uint pending[]; };
layout(push_constant) uniform Push { uint count; uint capacity; } pc;

void main() {
  uint i = flat_invocation_index();
  if (i >= pc.count) return;
  ivec3 c = keys[i].xyz;
  if (!block_coord_in_range(c)) {
    entry_out[i] = -2;
    atomicAdd(counters.out_of_range, 1u);
    return;
  }
  bool inserted;
  int e = hash_insert(c, pc.capacity, inserted);
  entry_out[i] = e;
  if (e < 0) {
    atomicAdd(counters.probe_overflows, 1u);
    return;
  }
  if (inserted) {
    uint n = atomicAdd(counters.new_count, 1u);
    pending[n] = uint(e);
  }
}
