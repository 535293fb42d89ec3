// Counters shared by the map's passes and read back by the host after each
// submission (engine/map/sparse_volume.h: MapCounters mirrors this).
// Before including, define MAP_COUNTERS_BINDING.

#ifndef MAP_STATE_GLSL
#define MAP_STATE_GLSL

layout(std430, set = 0, binding = MAP_COUNTERS_BINDING) coherent buffer MapCounters {
  int free_count;        // slots on the free list
  uint new_count;        // entries inserted by this frame's allocation
  uint touched_count;    // entries touched by this frame's rays
  uint probe_overflows;  // inserts that probed HASH_MAX_PROBES entries in vain
  uint out_of_range;     // blocks outside the packable coordinate range
  uint freed_count;      // blocks freed by garbage collection
  uint ray_overflows;    // rays that crossed more blocks than one pass walks
  uint reserved;
} counters;

#endif  // MAP_STATE_GLSL
