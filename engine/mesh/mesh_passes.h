#pragma once
// Marching cubes' compute passes (shaders/mesh), each declared once
// (engine/vk/pass.h), with the host mirror of their push constants. Every
// pass binds the arrays of shaders/common/mesh_volume.glsl (bindings 0-12);
// emit and emit_vertices bind their outputs after them. Binding names are
// the shaders' block names.

#include <cstdint>

#include "engine/vk/pass.h"

namespace semfuse::engine::mesh_passes {

using vk::storage;
using vk::texels;
using vk::uniform;

// The push constants every pass shares (shaders/common/mesh_volume.glsl).
struct MeshPush {
  uint32_t first_block;
  uint32_t block_count;
  uint32_t empty_block;
  uint32_t vertex_base;
  uint32_t triangle_base;
  float voxel_size;
  // The per-block arrays' device addresses (read by the ARRAYS_BY_ADDRESS
  // variant only): occupancy, neighbours, cube masks, cube configurations,
  // vertex rows.
  uint64_t array_addresses[5];
};
static_assert(sizeof(MeshPush) == 64);

#define SEMFUSE_MESH_VOLUME_BINDINGS                                                                 \
  uniform("VoxelPool"), storage("MeshBlocks"), storage("Neighbors"), storage("Occupancy"),         \
      storage("Samples"), storage("CubeMasks"), storage("VertexRows"), storage("BlockOffsets"),    \
      storage("BlockTotals"), uniform("McTable"), storage("CubeConfigs"), storage("VoxelPage"),      \
      texels("voxel_texels")

inline constexpr vk::PassBinding kVolumeBindings[] = {SEMFUSE_MESH_VOLUME_BINDINGS};
inline constexpr vk::PassDeclaration kOccupancy{"mesh/occupancy", kVolumeBindings, sizeof(MeshPush)};
inline constexpr vk::PassDeclaration kCubes{"mesh/cubes", kVolumeBindings, sizeof(MeshPush)};
inline constexpr vk::PassDeclaration kVertices{"mesh/vertices", kVolumeBindings, sizeof(MeshPush)};

inline constexpr vk::PassBinding kEmitBindings[] = {SEMFUSE_MESH_VOLUME_BINDINGS, storage("VertexList"),
                                                    storage("Triangles"), storage("EmitBlocks")};
inline constexpr vk::PassDeclaration kEmit{"mesh/emit", kEmitBindings, sizeof(MeshPush)};

inline constexpr vk::PassBinding kEmitVerticesBindings[] = {SEMFUSE_MESH_VOLUME_BINDINGS, storage("VertexList"),
                                                            storage("Vertices"), storage("Normals"),
                                                            storage("VertexEdges")};
inline constexpr vk::PassDeclaration kEmitVertices{"mesh/emit_vertices", kEmitVerticesBindings, sizeof(MeshPush)};

#undef SEMFUSE_MESH_VOLUME_BINDINGS

inline constexpr const vk::PassDeclaration* kAll[] = {&kOccupancy, &kCubes, &kVertices, &kEmit, &kEmitVertices};

}  // namespace semfuse::engine::mesh_passes
