#pragma once
// The sparse volume's compute passes (shaders/map), each declared once
// (engine/vk/pass.h), with the host mirrors of their push constants.
// Binding names are the shaders' block names; SparseVolume::resources()
// binds the volume's buffers under them.

#include <cstdint>

#include "engine/vk/pass.h"

namespace semfuse::engine::map_passes {

using vk::storage;
using vk::uniform;

struct RehashPush {
  uint32_t old_capacity;
  uint32_t new_capacity;
};
struct CountPush {
  uint32_t count;
};
struct AssignPush {
  uint32_t first;
  uint32_t count;
  int32_t free_top;
  uint32_t from_counters;
};
struct KeysPush {
  uint32_t count;
  uint32_t capacity;
};

// Binds the new table as BlockHashTable and the old one as OldTable.
inline constexpr vk::PassBinding kRehashBindings[] = {storage("BlockHashTable"), storage("OldTable"),
                                                      storage("Pending"), storage("MapCounters")};
inline constexpr vk::PassDeclaration kRehash{"map/rehash", kRehashBindings, sizeof(RehashPush)};

inline constexpr vk::PassBinding kCountersOnly[] = {storage("MapCounters")};
inline constexpr vk::PassDeclaration kPlanAssign{"map/plan_assign", kCountersOnly, 0};
inline constexpr vk::PassDeclaration kFinishAssign{"map/finish_assign", kCountersOnly, sizeof(CountPush)};

inline constexpr vk::PassBinding kAssignPendingBindings[] = {storage("BlockHashTable"), storage("Pending"),
                                                             storage("FreeSlots"), storage("Slots"),
                                                             storage("MapCounters")};
inline constexpr vk::PassDeclaration kAssignPending{"map/assign_pending", kAssignPendingBindings, sizeof(AssignPush)};

// Batch operations on explicit keys (tests, tools).
inline constexpr vk::PassBinding kInsertKeysBindings[] = {storage("BlockHashTable"), storage("Keys"),
                                                          storage("EntryOut"), storage("Pending"),
                                                          storage("MapCounters")};
inline constexpr vk::PassDeclaration kInsertKeys{"map/insert_keys", kInsertKeysBindings, sizeof(KeysPush)};

inline constexpr vk::PassBinding kFindKeysBindings[] = {storage("BlockHashTable"), storage("Keys"),
                                                        storage("SlotOut")};
inline constexpr vk::PassDeclaration kFindKeys{"map/find_keys", kFindKeysBindings, sizeof(KeysPush)};

inline constexpr vk::PassBinding kEraseKeysBindings[] = {storage("BlockHashTable"), storage("Keys"),
                                                         storage("FreeSlots"), storage("Slots"),
                                                         storage("MapCounters")};
inline constexpr vk::PassDeclaration kEraseKeys{"map/erase_keys", kEraseKeysBindings, sizeof(KeysPush)};

inline constexpr const vk::PassDeclaration* kAll[] = {&kRehash,     &kPlanAssign, &kFinishAssign, &kAssignPending,
                                                      &kInsertKeys, &kFindKeys,   &kEraseKeys};

}  // namespace semfuse::engine::map_passes
