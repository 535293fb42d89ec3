// Counters shared by the map's passes and read back by the host after each
// submission (engine/map/sparse_volume.h: MapCounters mirrors this).
// Before including, define MAP_COUNTERS_BINDING for the counters (without
// it, only SlotRecord is declared).

#ifndef MAP_STATE_GLSL
#define MAP_STATE_GLSL

#ifdef MAP_COUNTERS_BINDING
layout(std430, set = 0, binding = MAP_COUNTERS_BINDING) coherent buffer MapCounters {
  int free_count;        // slots on the free list
  uint new_count;        // entries inserted by this frame's allocation
  uint touched_count;    // entries touched by this frame's rays
  uint probe_overflows;  // inserts that probed HASH_MAX_PROBES entries in vain
  uint out_of_range;     // blocks outside the packable coordinate range
  uint freed_count;      // blocks freed by garbage collection
  uint ray_overflows;    // rays that crossed more blocks than one pass walks
  uint assigned_count;   // new entries that got a slot in this submission
  int free_before;       // free_count when that assignment began
  uint gc_candidates;    // slots changed since the last collection
  uint assign_args[3];   // indirect dispatch arguments
  uint integrate_args[3];
  uint collect_args[3];  // one workgroup per collection candidate
  uint release_args[3];  // one invocation per collection candidate
  uint assignments;      // slot assignments ever made (the last generation handed out)
} counters;
#endif

// Per-slot record (engine/map/map_types.h: SlotRecord).
struct SlotRecord {
  ivec3 coord;
  uint live;
  uint candidate_epoch;  // the collection epoch that last listed this slot
  uint surface_epoch;    // the collection epoch that found surface in it
  uint generation;        // unique per slot assignment; 0 = never assigned
  uint pad1;
};

#endif  // MAP_STATE_GLSL
