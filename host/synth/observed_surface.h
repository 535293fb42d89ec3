#pragma once
// Which part of a synthetic scan's ground-truth mesh the scan observed.
// ScanNet's _vh_clean_2.ply is the scan's own reconstruction, so it holds
// what the sensor saw and little else; `semfuse synth` writes the same: the
// triangles that at least one frame saw, counted from the renderer's
// triangle ids (engine/render/mesh_renderer.h) and the sensor's depth
// (sensor_model.h). A pixel counts for its triangle when the sensor kept a
// measurement there (no dropout, edge or grazing hole) within the depth
// range the fusion integrates; occluded triangles never own a pixel.
// keep_triangles() cuts the observed part out of the mesh.

#include <cstdint>
#include <span>
#include <vector>

#include "host/synth/labelled_mesh.h"

namespace semfuse::host::synth {

class SurfaceObservations {
 public:
  // Depth in [depth_min_m, depth_max_m] counts (the fusion's rule:
  // engine::TsdfParams' depth_min and depth_max).
  SurfaceObservations(size_t triangle_count, float depth_min_m, float depth_max_m);

  // One frame: per pixel the rendered triangle (RenderedView::triangle:
  // index + 1, 0 = none) and the sensor's depth in millimetres (0 = none),
  // the same size. Throws std::invalid_argument on sizes that differ or a
  // triangle id past the mesh.
  void add_frame(std::span<const uint32_t> triangle_ids, std::span<const uint16_t> depth_mm);

  size_t frames() const { return frames_; }
  // Pixels that counted, per triangle, over all frames.
  const std::vector<uint32_t>& pixels_per_triangle() const { return pixels_; }
  // 1 for each triangle with at least `min_pixels` pixels, else 0.
  std::vector<uint8_t> observed(uint32_t min_pixels = 1) const;

 private:
  std::vector<uint32_t> pixels_;
  uint16_t min_mm_, max_mm_;
  size_t frames_ = 0;
};

// The triangles of `mesh` whose `keep` is non-zero, with the vertices they
// use: vertices keep their order and every per-vertex array (positions,
// normals, colours, labels, instances, segments) follows them; indices are
// re-numbered; triangles keep their order. `keep` holds one entry per
// triangle (std::invalid_argument otherwise).
LabelledMesh keep_triangles(const LabelledMesh& mesh, std::span<const uint8_t> keep);

// Total area of the triangles whose `keep` is non-zero (all of them with an
// empty `keep`), square metres, summed in triangle order.
double triangle_area(const engine::TriangleMesh& mesh, std::span<const uint8_t> keep = {});

}  // namespace semfuse::host::synth
