#pragma once
// The CPU twin of engine/render/mesh_renderer.h: one ray per pixel through
// the pixel centre, Moller-Trumbore against every triangle a bounding-volume
// hierarchy does not rule out, the nearest hit kept. It fills the same
// RenderedView fields by the same rules:
// - depth: the hit's camera z (the ray direction has camera z = 1, so the ray
//   parameter is the depth); hits outside [near, far] do not count;
// - colour: the vertex colours interpolated with the hit's barycentric
//   coordinates, rounded to the nearest integer, alpha 255;
// - label and instance: the hit triangle's first vertex's, as the
//   rasterizer's provoking-vertex rule gives;
// - triangle: the hit triangle's index plus 1 (the renderer's triangle ids);
// - both sides of a triangle are hit; between hits at exactly the same depth
//   the lower triangle index wins, as the rasterizer's first-drawn rule.
// Pixels on an edge two triangles share hit one of them (edges count as
// inside), where the rasterizer's fill rule picks one too; the two may pick
// different ones, which is why tests compare labels away from edges.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/render/render_types.h"

namespace semfuse::reference {

class RayCaster {
 public:
  // Validates the mesh (throws std::invalid_argument like the renderer) and
  // copies what it needs, so the arrays may go away afterwards.
  explicit RayCaster(const engine::LabelledMeshView& mesh);

  struct Hit {
    double t = 0.0;         // ray parameter of the hit
    uint32_t triangle = 0;  // index into the triangle list
    double b1 = 0.0, b2 = 0.0;  // barycentric weights of the triangle's second and third vertex
  };
  // The nearest hit with t_min <= t <= t_max along origin + t * direction.
  std::optional<Hit> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_min,
                          double t_max) const;

  // Validates the camera (std::invalid_argument) and casts every pixel.
  engine::RenderedView render(const engine::RenderCamera& camera) const;

 private:
  struct Node {
    Eigen::Vector3d lo, hi;  // bounds of every triangle below
    uint32_t first = 0;      // leaf: first entry in order_; inner: index of the left child (right = left + 1)
    uint32_t count = 0;      // leaf: triangles; 0 for an inner node
  };
  void build(uint32_t node, uint32_t begin, uint32_t end);
  bool intersect(uint32_t triangle, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, Hit& hit) const;

  std::vector<Eigen::Vector3d> vertices_;
  std::vector<uint8_t> colors_;
  std::vector<uint16_t> labels_, instances_;
  std::vector<uint32_t> indices_;
  std::vector<uint32_t> order_;  // triangle indices, grouped by leaf
  std::vector<Node> nodes_;
};

}  // namespace semfuse::reference
