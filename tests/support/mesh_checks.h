#pragma once
// Topology and accuracy checks on triangle meshes, shared by the mesh tests.

#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <utility>

#include "engine/mesh/triangle_mesh.h"

namespace semfuse::test {

struct EdgeCounts {
  size_t boundary = 0;      // undirected edges in one triangle
  size_t non_manifold = 0;  // undirected edges in three or more
  size_t misoriented = 0;   // directed edges used twice (inconsistent winding)
};

inline EdgeCounts count_edges(const engine::TriangleMesh& mesh) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = mesh.indices[3 * t + k], b = mesh.indices[3 * t + (k + 1) % 3];
      directed[{a, b}]++;
    }
  }
  EdgeCounts out;
  for (const auto& [edge, n] : directed) {
    if (n > 1) out.misoriented++;
    const auto reverse = directed.find({edge.second, edge.first});
    const int total = n + (reverse == directed.end() ? 0 : reverse->second);
    if (edge.first < edge.second || reverse == directed.end()) {
      if (total == 1) out.boundary++;
      if (total > 2) out.non_manifold++;
    }
  }
  return out;
}

// A closed surface: every edge in exactly two triangles, wound consistently.
#define EXPECT_CLOSED_AND_ORIENTED(mesh)                      \
  do {                                                        \
    const ::semfuse::test::EdgeCounts edges_ = ::semfuse::test::count_edges(mesh); \
    EXPECT_EQ(edges_.boundary, 0u) << "open edges";           \
    EXPECT_EQ(edges_.non_manifold, 0u) << "non-manifold edges"; \
    EXPECT_EQ(edges_.misoriented, 0u) << "inconsistent winding"; \
  } while (0)

// Mean of |distance(vertex)| over the mesh's vertices.
inline double mean_vertex_distance(const engine::TriangleMesh& mesh,
                                   const std::function<double(double, double, double)>& distance) {
  double sum = 0;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    sum += std::abs(distance(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]));
  }
  return mesh.vertex_count() ? sum / mesh.vertex_count() : 0.0;
}

}  // namespace semfuse::test
