#pragma once
// The synthetic scene's ground truth: a triangle mesh in which every vertex
// carries its NYU40 class, its object instance and its segment, built from
// primitives by MeshBuilder.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "engine/mesh/triangle_mesh.h"

namespace semfuse::host::synth {

struct LabelledMesh {
  engine::TriangleMesh mesh;        // positions, normals (into free space), albedo colours, indices
  std::vector<uint16_t> labels;     // NYU40 id per vertex
  std::vector<uint16_t> instances;  // object id + 1 per vertex (ScanNet's instance convention)
  std::vector<uint32_t> segments;   // segment per vertex: one per primitive part
};

// What a primitive is part of.
struct PartInfo {
  uint16_t label = 0;     // NYU40 id
  uint16_t instance = 0;  // object id + 1
  std::array<uint8_t, 3> albedo{200, 200, 200};
};

// Which faces of a box to build: faces that rest on the floor or against a
// wall are never seen, and ScanNet's meshes hold only what the sensor saw.
enum BoxFace : uint32_t {
  kFaceMinusX = 1,
  kFacePlusX = 2,
  kFaceMinusY = 4,
  kFacePlusY = 8,
  kFaceMinusZ = 16,
  kFacePlusZ = 32,
  kAllFaces = 63,
};

// Builds a LabelledMesh from primitives. Every primitive is tessellated so no
// triangle edge is longer than `max_edge`, which makes the ground-truth
// vertices dense enough for per-vertex evaluation (ScanNet's meshes have
// about 2-5 cm between vertices). Each primitive is one segment.
class MeshBuilder {
 public:
  explicit MeshBuilder(float max_edge) : max_edge_(max_edge) {}

  // A planar grid over origin + s * u + t * v (s, t in 0..1), facing u x v.
  void add_grid(const PartInfo& part, const Eigen::Vector3f& origin, const Eigen::Vector3f& u,
                const Eigen::Vector3f& v);
  // An axis-aligned box [lo, hi] in the frame `pose`; outward normals, or
  // inward ones (a room seen from inside) with `inward`.
  void add_box(const PartInfo& part, const Eigen::Isometry3f& pose, const Eigen::Vector3f& lo,
               const Eigen::Vector3f& hi, uint32_t faces = kAllFaces, bool inward = false);
  // A vertical cylinder around (x, y) in the frame `pose`, from z0 to z1,
  // with a top cap (and a bottom cap when `bottom_cap`).
  void add_cylinder(const PartInfo& part, const Eigen::Isometry3f& pose, const Eigen::Vector2f& centre,
                    float radius, float z0, float z1, bool bottom_cap = false);
  // A hanging sheet (curtains): x across 0..width, z from z0 to z1, folded
  // in y as amplitude * sin(2 pi folds x / width); both sides.
  void add_folded_sheet(const PartInfo& part, const Eigen::Isometry3f& pose, float width, float z0, float z1,
                        float amplitude, int folds);

  const LabelledMesh& mesh() const { return mesh_; }
  LabelledMesh take() { return std::move(mesh_); }

 private:
  uint32_t add_vertex(const PartInfo& part, const Eigen::Vector3f& p, const Eigen::Vector3f& n);
  void add_triangle(uint32_t a, uint32_t b, uint32_t c);
  int divisions(float length) const;

  float max_edge_;
  uint32_t segment_ = 0;  // the segment the current primitive's vertices get
  LabelledMesh mesh_;
};

}  // namespace semfuse::host::synth
