#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// After slot assignment, before integration, with voxel layers: when the
// work list holds 128 quads for every block the frame touches, the listing
// integration pass gets the frame's workgroups and the plain one none;
// otherwise the other way round, and the frame is marked deferred: the host
// lists it once the list has grown (common/layer_work.glsl). Starts the
// frame's list empty.
#define MAP_COUNTERS_BINDING 0
#include "common/map_state.glsl"
#define LAYER_WORK_BINDING 1
#include "common/layer_work.glsl"

layout(local_size_x = 1) in;

void main() {
  uvec3 args = uvec3(counters.integrate_args[0], counters.integrate_args[1], counters.integrate_args[2]);
  uvec3 none = uvec3(0u, 1u, 1u);
  bool fits = counters.touched_count <= uint(layer_work.items.length()) / 128u;
  uvec3 list = fits ? args : none, geometry = fits ? none : args;
  layer_work.list_args[0] = list.x;
  layer_work.list_args[1] = list.y;
  layer_work.list_args[2] = list.z;
  layer_work.geometry_args[0] = geometry.x;
  layer_work.geometry_args[1] = geometry.y;
  layer_work.geometry_args[2] = geometry.z;
  layer_work.item_count = 0u;
  layer_work.lost_items = 0u;
  layer_work.deferred = fits ? 0u : 1u;
}
