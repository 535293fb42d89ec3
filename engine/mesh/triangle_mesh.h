#pragma once
// An indexed triangle mesh on the host: what marching cubes produces and the
// exporters write. Arrays are flat (xyz, xyz, ...) so they copy straight to
// and from GPU buffers and file formats.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace semfuse::engine {

struct TriangleMesh {
  std::vector<float> positions;  // 3 per vertex, metres, world frame
  std::vector<float> normals;    // 3 per vertex, unit length, pointing into free space
  std::vector<uint8_t> colors;   // 3 per vertex, RGB
  std::vector<uint32_t> indices; // 3 per triangle, counter-clockwise seen from free space

  // Semantic meshes only (empty otherwise): the fused class confidences
  // C(v) of each vertex, `class_count` per vertex in the run's class order
  // (host::ClassSet), and the fused reliability weight W(v) per vertex
  // (seed 002, eq. 1-4 and 6).
  uint32_t class_count = 0;
  std::vector<float> class_confidences;
  std::vector<float> reliability;

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return indices.size() / 3; }
};

}  // namespace semfuse::engine
