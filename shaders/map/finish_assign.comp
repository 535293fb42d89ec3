#version 460
#extension GL_GOOGLE_include_directive : require
#include "common/core.glsl"
// Takes the slots assign_pending handed out off the free list.
#define MAP_COUNTERS_BINDING 0
#include "common/map_state.glsl"

layout(local_size_x = 1) in;
layout(push_constant) uniform Push { uint count; } pc;

void main() { counters.free_count -= int(pc.count); }
