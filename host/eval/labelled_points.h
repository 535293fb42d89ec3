#pragma once
// The prediction an evaluation scores: points with one label each, read from
// a PLY whose vertices carry x y z and a `label` property, the way ScanNet's
// *_vh_clean_2.labels.ply stores nyu40 ids (`ushort label`, 0 = unlabelled).
// Faces and every other property or element are skipped: the protocols treat
// a mesh as its vertices, so a labelled point cloud scores the same.

#include <cstdint>
#include <filesystem>
#include <vector>

namespace semfuse::host {

struct LabelledPoints {
  std::vector<float> positions;  // 3 per point
  std::vector<uint16_t> labels;  // one per point: the label id (an nyu40 id for ScanNet classes)

  size_t size() const { return labels.size(); }
};

// Reads x y z (any PLY scalar type) and `label` (a whole number 0..65535;
// ids that are no benchmark class count as "unknown" predictions). Throws
// ScanError naming the file when it is missing, is no PLY, has no vertex
// element, lacks x, y, z or label, or holds a non-finite position or a label
// that is not a whole number in range (naming the vertex).
LabelledPoints read_labelled_points_ply(const std::filesystem::path& path);

}  // namespace semfuse::host
