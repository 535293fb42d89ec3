#pragma once
// The shape every mesh reader promises its callers (which index positions
// by the triangles' vertex indices without checking again): 3 floats per
// vertex, normals and colours either absent or one per vertex, labels
// likewise, and every index naming a vertex.
#include <string>

#include "engine/mesh/triangle_mesh.h"
#include "fuzz_support.h"
#include "host/io/vertex_labels.h"

namespace semfuse::fuzz {

inline void check_mesh(const engine::TriangleMesh& m, const host::VertexLabels* labels, const std::string& reader) {
  const size_t n = m.vertex_count();
  if (m.positions.size() % 3) finding(reader + ": positions are not 3 per vertex");
  if (m.indices.size() % 3) finding(reader + ": indices are not 3 per triangle");
  if (!m.normals.empty() && m.normals.size() != 3 * n) finding(reader + ": normals are not one per vertex");
  if (!m.colors.empty() && m.colors.size() != 3 * n) finding(reader + ": colours are not one per vertex");
  for (uint32_t i : m.indices) {
    if (i >= n) finding(reader + ": index " + std::to_string(i) + " past the " + std::to_string(n) + " vertices");
  }
  if (labels && !labels->ids.empty() && labels->ids.size() != n) finding(reader + ": labels are not one per vertex");
  if (labels && !labels->confidences.empty() && labels->confidences.size() != n) {
    finding(reader + ": confidences are not one per vertex");
  }
}

}  // namespace semfuse::fuzz
