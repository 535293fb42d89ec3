#pragma once
// The consistency every mesh exporter needs before it writes a byte: whole
// xyz triples, normals and colours (when present) one per vertex, whole
// triangles, every index below the vertex count. One check, so the PLY and
// glTF writers refuse the same meshes with the same words.

#include "engine/mesh/triangle_mesh.h"

namespace semfuse::host {

// Throws std::invalid_argument saying what is inconsistent; the writers
// prefix the file they were asked to write.
void check_mesh_arrays(const engine::TriangleMesh& mesh);

}  // namespace semfuse::host
