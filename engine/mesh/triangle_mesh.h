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

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return indices.size() / 3; }
};

}  // namespace semfuse::engine
