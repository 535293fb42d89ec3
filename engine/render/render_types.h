#pragma once
// What the renderer (engine/render/mesh_renderer.h) and its CPU twin
// (tests/reference/ray_caster.h) take in and give back: a triangle mesh with
// per-vertex colour, label and instance; a pinhole camera; the rendered
// images. Both sides validate input with the functions here, so they accept
// and reject the very same meshes and cameras.
//
// Conventions: the camera's are engine/camera/pinhole.h's, shared with the
// TSDF integration (engine/fusion); besides,
// - images are row-major, row 0 at the top (v = 0);
// - depth is camera z in metres (not the distance along the ray), 0 where
//   no surface lies between the near and far planes.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/camera/pinhole.h"

namespace semfuse::engine {

// A labelled triangle mesh, viewed in place: the caller owns the arrays and
// keeps them alive while the view is used.
struct LabelledMeshView {
  std::span<const float> positions;     // 3 per vertex, metres, world frame
  std::span<const uint8_t> colors;      // 3 per vertex, RGB8
  std::span<const uint16_t> labels;     // 1 per vertex (e.g. an nyu40 id), 0 = none
  std::span<const uint16_t> instances;  // 1 per vertex, 0 = none
  std::span<const uint32_t> indices;    // 3 per triangle, either winding (both sides render)

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return indices.size() / 3; }

  // Throws std::invalid_argument saying what is wrong: array sizes that
  // disagree with the vertex count, an index count not a multiple of 3, an
  // index past the last vertex, a position that is not finite.
  void validate() const;
};

struct RenderCamera {
  uint32_t width = 0, height = 0;
  PinholeIntrinsics intrinsics;
  Eigen::Matrix4d camera_to_world = Eigen::Matrix4d::Identity();  // rigid
  float near_m = 0.05f;  // surfaces with camera z outside [near, far] are not seen
  float far_m = 20.0f;

  // Throws std::invalid_argument: an empty image, focal lengths not positive
  // and finite, a non-finite principal point, near/far not 0 < near < far, a
  // pose that is not finite, not rigid (rotation orthonormal within 1e-3) or
  // whose last row is not (0, 0, 0, 1).
  void validate() const;
  // The rigid inverse [R^T | -R^T t], as the TSDF integration computes it.
  Eigen::Matrix4d world_to_camera() const;
};

// One rendered camera. Every image has width * height pixels, row-major.
struct RenderedView {
  uint32_t width = 0, height = 0;
  std::vector<float> depth;        // camera z, metres; 0 = no surface
  std::vector<uint8_t> rgba;       // 4 per pixel: interpolated vertex colour, alpha 255; all 0 = no surface
  std::vector<uint16_t> label;     // the triangle's first vertex's label; 0 = none or no surface
  std::vector<uint16_t> instance;  // likewise for the instance
  // The triangle's index in the mesh's triangle list plus 1; 0 = no surface.
  // Only from a renderer built with triangle ids (else empty); the ray
  // caster always fills it.
  std::vector<uint32_t> triangle;

  size_t pixel_count() const { return static_cast<size_t>(width) * height; }
  // Sizes every image for width x height and zeroes it; `triangle` too with
  // `triangles`, else it is emptied.
  void reset(uint32_t width, uint32_t height, bool triangles = false);
};

}  // namespace semfuse::engine
