#pragma once
// The labelled .glb exporter: a labelled mesh (vertex_labels.h) as glTF 2.0
// binary, validator-clean, that a viewer shows one class at a time.
//
// - The vertices are stored once: POSITION, NORMAL (unit length, repaired as
//   write_glb repairs them), COLOR_0 (normalized unsigned byte; the class
//   palette, or the camera colour with ColorMode::rgb), and two custom
//   attributes, _LABEL (the class id as UNSIGNED_SHORT, not normalized: glTF
//   forbids UNSIGNED_INT for application-specific attributes, and ids fit 16
//   bits) and _CONFIDENCE (FLOAT, the label's fused confidence).
// - One node per class that owns triangles, in ClassSet order, then one
//   named "unlabelled" for triangles without a class. Each node is a mesh
//   of one primitive over the shared vertex accessors with its own indices:
//   the triangles of that class, in mesh order. A triangle's class is the
//   majority label of its vertices (triangle_labels). Node names are the
//   class names; node extras hold {"class_id", "class_name"}.
// - asset.extras: the caller's object plus "classes": the class set's name,
//   the colour mode, the triangle rule, and a table with, per class in set
//   order, id, name, colour [r, g, b], vertex count, triangle count and its
//   node index (absent when the class has no node), plus an "unlabelled"
//   entry (id 0) with the same fields.
//
// read_glb (gltf_reader.h) reads it back exactly: the same vertices in the
// same order, labels and confidences, and the triangles grouped by node.

#include <filesystem>
#include <nlohmann/json.hpp>

#include "engine/mesh/triangle_mesh.h"
#include "host/io/vertex_labels.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

// extras must be a JSON object without a "classes" member, or null. Throws
// std::runtime_error naming `path` when `mesh` is not a labelled mesh for
// `classes`, is inconsistent (as write_glb), the extras are refused, or the
// write fails; nothing is left at `path` then. A mesh without triangles is a
// scene with no nodes whose extras still hold the table.
void write_labelled_glb(const std::filesystem::path& path, const engine::TriangleMesh& mesh, const ClassSet& classes,
                        ColorMode colors = ColorMode::classes, const nlohmann::json& extras = nullptr);

}  // namespace semfuse::host
