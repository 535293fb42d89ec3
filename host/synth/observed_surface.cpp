#include "host/synth/observed_surface.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace semfuse::host::synth {

namespace {

// Millimetres, as the sensor's depth is stored: the lowest value >= m and the
// highest <= m, so the range holds exactly the depths the fusion keeps.
uint16_t mm_at_least(float metres) {
  return static_cast<uint16_t>(std::clamp(std::ceil(metres * 1000.0f), 1.0f, 65535.0f));
}
uint16_t mm_at_most(float metres) {
  return static_cast<uint16_t>(std::clamp(std::floor(metres * 1000.0f), 0.0f, 65535.0f));
}

}  // namespace

SurfaceObservations::SurfaceObservations(size_t triangle_count, float depth_min_m, float depth_max_m)
    : pixels_(triangle_count, 0), min_mm_(mm_at_least(depth_min_m)), max_mm_(mm_at_most(depth_max_m)) {
  if (!(depth_min_m >= 0.0f && depth_min_m <= depth_max_m)) {
    throw std::invalid_argument("surface observations: the depth range must be 0 <= min <= max");
  }
}

void SurfaceObservations::add_frame(std::span<const uint32_t> triangle_ids, std::span<const uint16_t> depth_mm) {
  if (triangle_ids.size() != depth_mm.size()) {
    throw std::invalid_argument("surface observations: " + std::to_string(triangle_ids.size()) +
                                " triangle ids but " + std::to_string(depth_mm.size()) + " depth pixels");
  }
  const size_t triangles = pixels_.size();
  for (size_t p = 0; p < triangle_ids.size(); ++p) {
    const uint32_t id = triangle_ids[p];
    if (id == 0) continue;
    if (id > triangles) {
      throw std::invalid_argument("surface observations: pixel " + std::to_string(p) + " names triangle " +
                                  std::to_string(id - 1) + " of a mesh of " + std::to_string(triangles));
    }
    const uint16_t d = depth_mm[p];
    if (d < min_mm_ || d > max_mm_) continue;  // a hole (0) or outside the fused range
    // Saturating: a triangle cannot own more pixels than 2^32 - 1 in any scan
    // that fits a .sens, but the count must never wrap to "unseen".
    if (pixels_[id - 1] != std::numeric_limits<uint32_t>::max()) ++pixels_[id - 1];
  }
  ++frames_;
}

std::vector<uint8_t> SurfaceObservations::observed(uint32_t min_pixels) const {
  std::vector<uint8_t> seen(pixels_.size());
  for (size_t t = 0; t < pixels_.size(); ++t) seen[t] = pixels_[t] >= std::max(min_pixels, 1u) ? 1 : 0;
  return seen;
}

LabelledMesh keep_triangles(const LabelledMesh& mesh, std::span<const uint8_t> keep) {
  const engine::TriangleMesh& m = mesh.mesh;
  if (keep.size() != m.triangle_count()) {
    throw std::invalid_argument("keep_triangles: " + std::to_string(keep.size()) + " flags for " +
                                std::to_string(m.triangle_count()) + " triangles");
  }
  constexpr uint32_t kDropped = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> new_index(m.vertex_count(), kDropped);
  for (size_t t = 0; t < keep.size(); ++t) {
    if (!keep[t]) continue;
    for (int k = 0; k < 3; ++k) new_index[m.indices[3 * t + k]] = 0;  // used; numbered below
  }
  LabelledMesh out;
  engine::TriangleMesh& o = out.mesh;
  uint32_t next = 0;
  for (size_t v = 0; v < new_index.size(); ++v) {
    if (new_index[v] == kDropped) continue;
    new_index[v] = next++;
    o.positions.insert(o.positions.end(), m.positions.begin() + 3 * v, m.positions.begin() + 3 * v + 3);
    if (!m.normals.empty()) o.normals.insert(o.normals.end(), m.normals.begin() + 3 * v, m.normals.begin() + 3 * v + 3);
    if (!m.colors.empty()) o.colors.insert(o.colors.end(), m.colors.begin() + 3 * v, m.colors.begin() + 3 * v + 3);
    if (!mesh.labels.empty()) out.labels.push_back(mesh.labels[v]);
    if (!mesh.instances.empty()) out.instances.push_back(mesh.instances[v]);
    if (!mesh.segments.empty()) out.segments.push_back(mesh.segments[v]);
  }
  for (size_t t = 0; t < keep.size(); ++t) {
    if (!keep[t]) continue;
    for (int k = 0; k < 3; ++k) o.indices.push_back(new_index[m.indices[3 * t + k]]);
  }
  return out;
}

double triangle_area(const engine::TriangleMesh& mesh, std::span<const uint8_t> keep) {
  if (!keep.empty() && keep.size() != mesh.triangle_count()) {
    throw std::invalid_argument("triangle_area: " + std::to_string(keep.size()) + " flags for " +
                                std::to_string(mesh.triangle_count()) + " triangles");
  }
  const auto at = [&](uint32_t v) {
    return Eigen::Vector3d(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
  };
  double area = 0.0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    if (!keep.empty() && !keep[t]) continue;
    const Eigen::Vector3d a = at(mesh.indices[3 * t]), b = at(mesh.indices[3 * t + 1]), c = at(mesh.indices[3 * t + 2]);
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

}  // namespace semfuse::host::synth
