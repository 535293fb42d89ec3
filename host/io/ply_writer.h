#pragma once
// Binary little-endian PLY: float x y z nx ny nz, uchar red green blue per
// vertex, uchar-counted uint index lists per face. MeshLab, Open3D and
// ScanNet's tools read it. Written to a temporary name, renamed when whole.
//
// Labelled meshes add, after the colour, the vertex properties of ScanNet's
// *_vh_clean_2.labels.ply, `ushort label` (the class id; for the built-in
// class sets the nyu40 id, which is what ScanNet's scripts and `semfuse eval`
// read), plus `float confidence` (the label's fused confidence). Tools that
// read properties by name (plyfile, Open3D, read_scannet_labels_ply) skip
// what they do not know.

#include <filesystem>

#include "engine/mesh/triangle_mesh.h"
#include "host/io/vertex_labels.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

// The plain mesh (class confidences, if any, are not written). Missing
// normals are written as zeros, missing colours as grey (200).
void write_ply(const std::filesystem::path& path, const engine::TriangleMesh& mesh);

// A labelled mesh (vertex_labels.h): per vertex label and confidence, the
// colour from the class palette (ColorMode::classes) or the camera colour
// (ColorMode::rgb; grey where the mesh has none). Throws std::runtime_error
// naming `path` when `mesh` is not a labelled mesh for `classes`, has
// indices out of range, or the write fails; nothing is left at `path` then.
void write_labelled_ply(const std::filesystem::path& path, const engine::TriangleMesh& mesh, const ClassSet& classes,
                        ColorMode colors = ColorMode::classes);

}  // namespace semfuse::host
