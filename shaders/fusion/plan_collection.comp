#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Sizes the indirect dispatches of garbage collection: one workgroup (steps
// 1 and 2) or one invocation (step 3) per slot changed since the last
// collection.
#define MAP_COUNTERS_BINDING 0
#include "common/map_state.glsl"

layout(local_size_x = 1) in;

void main() {
  uvec3 a = dispatch_args_for(counters.gc_candidates);
  counters.collect_args[0] = a.x;
  counters.collect_args[1] = a.y;
  counters.collect_args[2] = a.z;
  uvec3 b = dispatch_args_for((counters.gc_candidates + 63u) / 64u);
  counters.release_args[0] = b.x;
  counters.release_args[1] = b.y;
  counters.release_args[2] = b.z;
}
