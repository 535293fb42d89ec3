#pragma once
// Distance from points to a triangle mesh, for scoring reconstructions
// against ground-truth meshes. Triangles are binned in a uniform grid; a
// query visits the cells within its search radius. Plain and exact: the
// closest point on each candidate triangle, by regions of the triangle.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

namespace semfuse::simulation {

// Closest point to p on triangle (a, b, c).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c);

class TriangleMeshDistance {
 public:
  // positions: 3 floats per vertex; indices: 3 per triangle. `cell` is the
  // grid's cell edge in metres (a few times the typical triangle size).
  TriangleMeshDistance(std::span<const float> positions, std::span<const uint32_t> indices, double cell = 0.1);

  // Distance from p to the nearest triangle, or `max_distance` when none is
  // closer than that.
  double distance(const Eigen::Vector3d& p, double max_distance) const;

 private:
  using Cell = Eigen::Vector3i;
  int64_t key(const Cell& c) const;
  Cell cell_of(const Eigen::Vector3d& p) const;

  std::vector<Eigen::Vector3d> a_, b_, c_;  // triangle corners
  double cell_;
  std::unordered_map<int64_t, std::vector<uint32_t>> bins_;
};

}  // namespace semfuse::simulation
