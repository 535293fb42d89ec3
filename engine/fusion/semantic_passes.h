#pragma once
// Semantic fusion's own compute passes (engine/fusion/semantic_fusion.h),
// each declared once (engine/vk/pass.h): the update of the quads the
// integration pass listed, and the per-vertex confidences of a mesh.
// Binding names are the shaders' block names.

#include <cstdint>

#include "engine/vk/pass.h"

namespace semfuse::engine::semantic_passes {

using vk::storage;
using vk::texels;
using vk::uniform;

struct VertexPush {
  uint32_t vertex_count;
};

inline constexpr vk::PassBinding kUpdateBindings[] = {uniform("SemanticPool"), texels("pixel_records"),
                                                      storage("LayerWork"), storage("SemanticPage"),
                                                      texels("semantic_texels")};
inline constexpr vk::PassDeclaration kUpdateSemantics{"fusion/update_semantics", kUpdateBindings, 0};

inline constexpr vk::PassBinding kVertexBindings[] = {
    uniform("SemanticPool"), uniform("LayerRows"),   storage("Slots"),        storage("VertexEdges"),
    storage("Confidences"),  storage("Reliability"), storage("SemanticPage"), texels("semantic_texels"),
    storage("LayerRowsPage")};
inline constexpr vk::PassDeclaration kSemanticVertices{"mesh/semantic_vertices", kVertexBindings,
                                                       sizeof(VertexPush)};

inline constexpr const vk::PassDeclaration* kAll[] = {&kUpdateSemantics, &kSemanticVertices};

}  // namespace semfuse::engine::semantic_passes
