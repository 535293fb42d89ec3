#pragma once
// A TriangleMesh read back from a PLY: semfuse's own mesh.ply (what
// `render-labels` refines and renders) and the binary files close to it,
// ScanNet's *_vh_clean_2.labels.ply among them. The file is read by
// semfuse's one PLY reader (host/scan/ply_reader.h); this module holds the
// layout contract below and turns the decoded columns into a mesh.

#include <filesystem>

#include "engine/mesh/triangle_mesh.h"
#include "host/io/vertex_labels.h"

namespace semfuse::host {

// Reads what write_ply and write_labelled_ply write (host/io/ply_writer.h),
// and other binary little-endian PLYs with float or double x y z, optional
// nx ny nz and uchar red green blue, triangle faces as uchar-counted int or
// uint lists, and no other elements. With `labels`, an integer `label`
// property lands in labels->ids and a float `confidence` property in
// labels->confidences; each stays empty when the file lacks it. Throws
// ScanError naming the file and what is wrong when it cannot.
engine::TriangleMesh read_ply(const std::filesystem::path& path, VertexLabels* labels = nullptr);

}  // namespace semfuse::host
