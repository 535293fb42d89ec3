#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// After slot assignment, before integration: picks this frame's form of
// semantic fusion (common/semantic_work.glsl). When the list holds 128
// quads for every block the frame touches, the listing integration pass
// gets the frame's workgroups and the in-place one none; otherwise the
// other way round. Starts the frame's list empty.
#define MAP_COUNTERS_BINDING 0
#include "common/map_state.glsl"
#define SEMANTIC_WORK_BINDING 1
#include "common/semantic_work.glsl"

layout(local_size_x = 1) in;

void main() {
  uvec3 args = uvec3(counters.integrate_args[0], counters.integrate_args[1], counters.integrate_args[2]);
  uvec3 none = uvec3(0u, 1u, 1u);
  bool fits = counters.touched_count <= uint(semantic_work.items.length()) / 128u;
  uvec3 list = fits ? args : none, inplace = fits ? none : args;
  semantic_work.list_args[0] = list.x;
  semantic_work.list_args[1] = list.y;
  semantic_work.list_args[2] = list.z;
  semantic_work.inplace_args[0] = inplace.x;
  semantic_work.inplace_args[1] = inplace.y;
  semantic_work.inplace_args[2] = inplace.z;
  semantic_work.item_count = 0u;
  semantic_work.lost_items = 0u;
}
