#pragma once
// The .glb mesh exporter: a TriangleMesh as glTF 2.0 binary that the Khronos
// glTF-Validator passes with no errors. One mesh node with one triangle
// primitive: POSITION (float VEC3, with bounds), NORMAL (float VEC3, unit
// length), COLOR_0 (normalized unsigned byte VEC3, padded to a 4-byte
// stride), UNSIGNED_INT indices, a matte vertex-colour material;
// asset.generator "semfuse <version>" and the caller's JSON (the run's
// parameters) as asset.extras. Layout rules live in GltfBuilder; this file
// only decides what a TriangleMesh becomes. Written to a temporary name and
// renamed when complete.

#include <cstddef>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "engine/mesh/triangle_mesh.h"

namespace semfuse::host {

// A mesh without triangles is written as a valid asset whose scene has no
// nodes (glTF accessors cannot be empty); read_glb gives it back empty.
// extras must be a JSON object or null. Throws std::runtime_error naming
// `path` for an inconsistent mesh (array sizes, indices out of range,
// non-finite positions), bad extras or an I/O error; nothing is left at
// `path` then.
void write_glb(const std::filesystem::path& path, const engine::TriangleMesh& mesh,
               const nlohmann::json& extras = nullptr);

// The normals write_glb stores. The validator requires unit length (within
// 5e-4); normals within 1e-4 of unit length are kept bit for bit, so a round
// trip is exact, and the others are repaired: a zero, non-finite or far-off
// normal (a flat spot of the TSDF gradient, a degenerate cube) becomes the
// area-weighted normal of the vertex's triangles, or (0, 0, 1) when those
// cancel or it has none. `repaired` (optional) counts the replaced ones.
std::vector<float> unit_normals(const engine::TriangleMesh& mesh, size_t* repaired = nullptr);

}  // namespace semfuse::host
