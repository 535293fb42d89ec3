#pragma once
// TSDF fusion's compute passes (shaders/fusion), each declared once
// (engine/vk/pass.h), with the host mirrors of their push constants.
// Binding names are the shaders' block names: SparseVolume::resources()
// binds the volume's, LayerWork::resources() the voxel layers' list and row
// generations, and TsdfIntegrator the frame's (FrameBlock, DepthImage,
// pixel_texels) and each dispatch's work list (Work).

#include <cstdint>

#include "engine/vk/pass.h"

namespace semfuse::engine::fusion_passes {

using vk::storage;
using vk::texels;
using vk::uniform;

// The integration passes' push constants (common/tsdf_integration.glsl).
struct WorkPush {
  uint32_t first;          // offset into the work list
  uint32_t count;
  uint32_t from_counters;  // 1: count is MapCounters::touched_count
  float band;              // the layers' band half-width, metres
};
struct EpochPush {
  uint32_t epoch;
};
struct ReleasePush {
  uint32_t epoch;
  uint32_t table_capacity;
};

inline constexpr vk::PassBinding kAllocateBindings[] = {storage("BlockHashTable"), storage("MapCounters"),
                                                        uniform("FrameBlock"),     storage("DepthImage"),
                                                        storage("Pending"),        storage("Touched")};
inline constexpr vk::PassDeclaration kAllocateBlocks{"fusion/allocate_blocks", kAllocateBindings, 0};

inline constexpr vk::PassBinding kIntegrateBindings[] = {
    storage("BlockHashTable"), uniform("VoxelPool"),   uniform("FrameBlock"), texels("pixel_texels"),
    storage("Work"),           storage("MapCounters"), storage("Slots"),      storage("Candidates"),
    storage("VoxelPage"),      texels("voxel_texels")};
inline constexpr vk::PassDeclaration kIntegrateTsdf{"fusion/integrate_tsdf", kIntegrateBindings, sizeof(WorkPush)};

// The same, listing the quads whose voxel-layer state changes.
inline constexpr vk::PassBinding kIntegrateLayersBindings[] = {
    storage("BlockHashTable"), uniform("VoxelPool"),   uniform("FrameBlock"), texels("pixel_texels"),
    storage("Work"),           storage("MapCounters"), storage("Slots"),      storage("Candidates"),
    storage("VoxelPage"),      texels("voxel_texels"), uniform("LayerRows"),  storage("LayerRowsPage"),
    storage("LayerWork")};
inline constexpr vk::PassDeclaration kIntegrateTsdfLayers{"fusion/integrate_tsdf_layers", kIntegrateLayersBindings,
                                                          sizeof(WorkPush)};

inline constexpr vk::PassBinding kPlanLayersBindings[] = {storage("MapCounters"), storage("LayerWork")};
inline constexpr vk::PassDeclaration kPlanLayers{"fusion/plan_layers", kPlanLayersBindings, 0};

inline constexpr vk::PassBinding kPlanLayerUpdateBindings[] = {storage("LayerWork")};
inline constexpr vk::PassDeclaration kPlanLayerUpdate{"fusion/plan_layer_update", kPlanLayerUpdateBindings, 0};

// Garbage collection.
inline constexpr vk::PassBinding kPlanCollectionBindings[] = {storage("MapCounters")};
inline constexpr vk::PassDeclaration kPlanCollection{"fusion/plan_collection", kPlanCollectionBindings, 0};

inline constexpr vk::PassBinding kSurfaceBindings[] = {uniform("VoxelPool"),  storage("MapCounters"),
                                                       storage("Slots"),      storage("Candidates"),
                                                       storage("VoxelPage"),  texels("voxel_texels")};
inline constexpr vk::PassDeclaration kFindSurfaceBlocks{"fusion/find_surface_blocks", kSurfaceBindings,
                                                        sizeof(EpochPush)};
inline constexpr vk::PassDeclaration kFreeEmptyBlocks{"fusion/free_empty_blocks", kSurfaceBindings,
                                                      sizeof(EpochPush)};

inline constexpr vk::PassBinding kReleaseBindings[] = {storage("BlockHashTable"), storage("MapCounters"),
                                                       storage("Slots"), storage("Candidates"), storage("FreeSlots")};
inline constexpr vk::PassDeclaration kReleaseEmptyBlocks{"fusion/release_empty_blocks", kReleaseBindings,
                                                         sizeof(ReleasePush)};

inline constexpr const vk::PassDeclaration* kAll[] = {
    &kAllocateBlocks, &kIntegrateTsdf,     &kIntegrateTsdfLayers, &kPlanLayers,        &kPlanLayerUpdate,
    &kPlanCollection, &kFindSurfaceBlocks, &kFreeEmptyBlocks,     &kReleaseEmptyBlocks};

}  // namespace semfuse::engine::fusion_passes
