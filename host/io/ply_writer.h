#pragma once
// Binary little-endian PLY: float x y z nx ny nz, uchar red green blue per
// vertex, uchar-counted uint index lists per face. MeshLab, Open3D and
// ScanNet's tools read it. Written to a temporary name, renamed when whole.

#include <filesystem>

#include "engine/mesh/triangle_mesh.h"

namespace semfuse::host {

void write_ply(const std::filesystem::path& path, const engine::TriangleMesh& mesh);

// Reads what write_ply writes (and other binary little-endian PLYs with the
// same vertex properties); throws naming the file when it cannot.
engine::TriangleMesh read_ply(const std::filesystem::path& path);

}  // namespace semfuse::host
