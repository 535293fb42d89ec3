#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// After allocation, on the device: hand out as many slots as the free list
// holds (the host grows the pool and repairs if that was short), and size the
// indirect dispatches of slot assignment and integration.
#define MAP_COUNTERS_BINDING 0
#include "common/map_state.glsl"

layout(local_size_x = 1) in;

void main() {
  uint assigned = min(counters.new_count, uint(max(counters.free_count, 0)));
  counters.assigned_count = assigned;
  counters.free_before = counters.free_count;
  counters.free_count -= int(assigned);
  uvec3 a = dispatch_args_for((assigned + 63u) / 64u);
  counters.assign_args[0] = a.x;
  counters.assign_args[1] = a.y;
  counters.assign_args[2] = a.z;
  uvec3 b = dispatch_args_for(counters.touched_count);
  counters.integrate_args[0] = b.x;
  counters.integrate_args[1] = b.y;
  counters.integrate_args[2] = b.z;
}
