#include "tests/reference/ray_caster.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace semfuse::reference {
namespace {

constexpr uint32_t kLeafTriangles = 4;

// Entry and exit parameters of a ray through an axis-aligned box; false
// when it misses. A direction component of 0 is handled apart so no 0 * inf
// appears.
bool ray_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
             double& t_enter, double& t_exit) {
  t_enter = -INFINITY;
  t_exit = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double t0 = (lo[a] - o[a]) / d[a];
    double t1 = (hi[a] - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    t_enter = std::max(t_enter, t0);
    t_exit = std::min(t_exit, t1);
  }
  return t_enter <= t_exit;
}

}  // namespace

RayCaster::RayCaster(const engine::LabelledMeshView& mesh) {
  mesh.validate();
  vertices_.resize(mesh.vertex_count());
  for (size_t i = 0; i < vertices_.size(); ++i) {
    vertices_[i] = Eigen::Vector3d(mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]);
  }
  colors_.assign(mesh.colors.begin(), mesh.colors.end());
  labels_.assign(mesh.labels.begin(), mesh.labels.end());
  instances_.assign(mesh.instances.begin(), mesh.instances.end());
  indices_.assign(mesh.indices.begin(), mesh.indices.end());
  const uint32_t triangles = static_cast<uint32_t>(indices_.size() / 3);
  order_.resize(triangles);
  for (uint32_t t = 0; t < triangles; ++t) order_[t] = t;
  if (triangles == 0) return;
  nodes_.reserve(2 * triangles);
  nodes_.emplace_back();
  build(0, 0, triangles);
}

// Median split on the longest axis of the triangles' centroids.
void RayCaster::build(uint32_t node, uint32_t begin, uint32_t end) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  Eigen::Vector3d clo = lo, chi = hi;
  auto centroid = [&](uint32_t t) {
    return (vertices_[indices_[3 * t]] + vertices_[indices_[3 * t + 1]] + vertices_[indices_[3 * t + 2]]) / 3.0;
  };
  for (uint32_t i = begin; i < end; ++i) {
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(vertices_[indices_[3 * order_[i] + k]]);
      hi = hi.cwiseMax(vertices_[indices_[3 * order_[i] + k]]);
    }
    const Eigen::Vector3d c = centroid(order_[i]);
    clo = clo.cwiseMin(c);
    chi = chi.cwiseMax(c);
  }
  nodes_[node].lo = lo;
  nodes_[node].hi = hi;
  if (end - begin <= kLeafTriangles) {
    nodes_[node].first = begin;
    nodes_[node].count = end - begin;
    return;
  }
  int axis = 0;
  const Eigen::Vector3d extent = chi - clo;
  if (extent[1] > extent[axis]) axis = 1;
  if (extent[2] > extent[axis]) axis = 2;
  const uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](uint32_t a, uint32_t b) { return centroid(a)[axis] < centroid(b)[axis]; });
  const uint32_t left = static_cast<uint32_t>(nodes_.size());
  nodes_.emplace_back();
  nodes_.emplace_back();
  nodes_[node].first = left;
  nodes_[node].count = 0;
  build(left, begin, mid);
  build(left + 1, mid, end);
}

// Moller-Trumbore, both sides, edges inclusive.
bool RayCaster::intersect(uint32_t triangle, const Eigen::Vector3d& o, const Eigen::Vector3d& d, Hit& hit) const {
  const Eigen::Vector3d& v0 = vertices_[indices_[3 * triangle]];
  const Eigen::Vector3d e1 = vertices_[indices_[3 * triangle + 1]] - v0;
  const Eigen::Vector3d e2 = vertices_[indices_[3 * triangle + 2]] - v0;
  const Eigen::Vector3d p = d.cross(e2);
  const double det = e1.dot(p);
  // Rays in the triangle's plane (or degenerate triangles) do not hit; the
  // scale keeps the test independent of units.
  if (std::abs(det) <= 1e-12 * e1.norm() * e2.norm() * d.norm()) return false;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - v0;
  const double b1 = s.dot(p) * inv;
  if (b1 < 0.0 || b1 > 1.0) return false;
  const Eigen::Vector3d q = s.cross(e1);
  const double b2 = d.dot(q) * inv;
  if (b2 < 0.0 || b1 + b2 > 1.0) return false;
  hit.t = e2.dot(q) * inv;
  hit.triangle = triangle;
  hit.b1 = b1;
  hit.b2 = b2;
  return true;
}

std::optional<RayCaster::Hit> RayCaster::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                              double t_min, double t_max) const {
  std::optional<Hit> best;
  if (nodes_.empty()) return best;
  std::vector<uint32_t> stack{0};
  while (!stack.empty()) {
    const Node& node = nodes_[stack.back()];
    stack.pop_back();
    double enter = 0, exit = 0;
    if (!ray_box(origin, direction, node.lo, node.hi, enter, exit)) continue;
    // Boxes are tested with a margin so a hit on the box's face, which
    // rounding can put just outside, is not lost.
    const double margin = 1e-9 * (1.0 + std::abs(enter) + std::abs(exit));
    if (exit < t_min - margin || enter > t_max + margin) continue;
    if (best && enter > best->t + margin) continue;
    if (node.count == 0) {
      stack.push_back(node.first);
      stack.push_back(node.first + 1);
      continue;
    }
    for (uint32_t i = node.first; i < node.first + node.count; ++i) {
      Hit hit;
      if (!intersect(order_[i], origin, direction, hit)) continue;
      if (hit.t < t_min || hit.t > t_max) continue;
      if (!best || hit.t < best->t || (hit.t == best->t && hit.triangle < best->triangle)) best = hit;
    }
  }
  return best;
}

engine::RenderedView RayCaster::render(const engine::RenderCamera& camera) const {
  camera.validate();
  engine::RenderedView view;
  view.reset(camera.width, camera.height, true);
  const Eigen::Matrix3d rotation = camera.camera_to_world.topLeftCorner<3, 3>();
  const Eigen::Vector3d origin = camera.camera_to_world.topRightCorner<3, 1>();
  const engine::PinholeIntrinsics& k = camera.intrinsics;
  for (uint32_t v = 0; v < camera.height; ++v) {
    for (uint32_t u = 0; u < camera.width; ++u) {
      // Through the pixel centre, u on an integer; camera z of the direction is 1.
      const Eigen::Vector3d dir_camera((u - double(k.cx)) / k.fx, (v - double(k.cy)) / k.fy, 1.0);
      const std::optional<Hit> hit = cast(origin, rotation * dir_camera, camera.near_m, camera.far_m);
      if (!hit) continue;
      const size_t pixel = size_t(v) * camera.width + u;
      const uint32_t* tri = &indices_[3 * hit->triangle];
      const double w[3] = {1.0 - hit->b1 - hit->b2, hit->b1, hit->b2};
      view.depth[pixel] = static_cast<float>(hit->t);
      for (int c = 0; c < 3; ++c) {
        double value = 0.0;
        for (int k3 = 0; k3 < 3; ++k3) value += w[k3] * colors_[3 * tri[k3] + c];
        view.rgba[4 * pixel + c] = static_cast<uint8_t>(std::clamp(std::floor(value + 0.5), 0.0, 255.0));
      }
      view.rgba[4 * pixel + 3] = 255;
      view.label[pixel] = labels_[tri[0]];
      view.instance[pixel] = instances_[tri[0]];
      view.triangle[pixel] = hit->triangle + 1;
    }
  }
  return view;
}

}  // namespace semfuse::reference
