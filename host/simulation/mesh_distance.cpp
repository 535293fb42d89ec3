#include "host/simulation/mesh_distance.h"

#include <algorithm>
#include <cmath>

namespace semfuse::simulation {

using Eigen::Vector3d;

Vector3d closest_point_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  // Barycentric regions: a vertex, an edge, or the face (Ericson, Real-Time
  // Collision Detection, 5.1.5), derived from the signs of dot products.
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = va + vb + vc;
  if (std::abs(denom) < 1e-300) return a;  // degenerate triangle
  return a + (vb / denom) * ab + (vc / denom) * ac;
}

TriangleMeshDistance::TriangleMeshDistance(std::span<const float> positions, std::span<const uint32_t> indices,
                                           double cell)
    : cell_(cell) {
  const auto vertex = [&](uint32_t i) {
    return Vector3d(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
  };
  const size_t triangles = indices.size() / 3;
  a_.reserve(triangles);
  b_.reserve(triangles);
  c_.reserve(triangles);
  for (size_t t = 0; t < triangles; ++t) {
    const Vector3d a = vertex(indices[3 * t]), b = vertex(indices[3 * t + 1]), c = vertex(indices[3 * t + 2]);
    a_.push_back(a);
    b_.push_back(b);
    c_.push_back(c);
    const Cell lo = cell_of(a.cwiseMin(b).cwiseMin(c)), hi = cell_of(a.cwiseMax(b).cwiseMax(c));
    for (int z = lo.z(); z <= hi.z(); ++z) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int x = lo.x(); x <= hi.x(); ++x) bins_[key({x, y, z})].push_back(static_cast<uint32_t>(t));
      }
    }
  }
}

int64_t TriangleMeshDistance::key(const Cell& c) const {
  const auto part = [](int v) { return static_cast<int64_t>(v + (1 << 20)) & 0x1FFFFF; };
  return (part(c.z()) << 42) | (part(c.y()) << 21) | part(c.x());
}

TriangleMeshDistance::Cell TriangleMeshDistance::cell_of(const Vector3d& p) const {
  return (p / cell_).array().floor().cast<int>();
}

double TriangleMeshDistance::distance(const Vector3d& p, double max_distance) const {
  double best = max_distance;
  const Cell lo = cell_of(p - Vector3d::Constant(max_distance)), hi = cell_of(p + Vector3d::Constant(max_distance));
  for (int z = lo.z(); z <= hi.z(); ++z) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const auto it = bins_.find(key({x, y, z}));
        if (it == bins_.end()) continue;
        for (const uint32_t t : it->second) {
          best = std::min(best, (closest_point_on_triangle(p, a_[t], b_[t], c_[t]) - p).norm());
        }
      }
    }
  }
  return best;
}

}  // namespace semfuse::simulation
