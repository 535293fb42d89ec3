#pragma once
// A quick look at a mesh: rendered with the engine's rasterizer from above,
// the ceiling cut away when the mesh has one, shaded by its normals, and
// written as a PNG. World z is taken as up (ScanNet's convention).

#include <cstdint>
#include <filesystem>

#include "engine/mesh/triangle_mesh.h"

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host {

struct PreviewOptions {
  uint32_t width = 960, height = 720;
};

// Writes `png` atomically; an empty mesh gives a blank image.
void write_mesh_preview(engine::vk::Context& context, const engine::TriangleMesh& mesh,
                        const std::filesystem::path& png, const PreviewOptions& options = {});

}  // namespace semfuse::host
