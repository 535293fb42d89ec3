#include "engine/render/render_types.h"

#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <string>

namespace semfuse::engine {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

std::string count_of(size_t n, const char* what) { return std::to_string(n) + " " + what; }

}  // namespace

void LabelledMeshView::validate() const {
  require(positions.size() % 3 == 0,
          "render mesh: " + count_of(positions.size(), "position floats") + ", not 3 per vertex");
  const size_t n = vertex_count();
  require(colors.size() == 3 * n, "render mesh: " + count_of(colors.size(), "colour bytes") + " for " +
                                      count_of(n, "vertices") + " (3 per vertex expected)");
  require(labels.size() == n,
          "render mesh: " + count_of(labels.size(), "labels") + " for " + count_of(n, "vertices"));
  require(instances.size() == n,
          "render mesh: " + count_of(instances.size(), "instances") + " for " + count_of(n, "vertices"));
  require(indices.size() % 3 == 0,
          "render mesh: " + count_of(indices.size(), "indices") + ", not 3 per triangle");
  for (size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] >= n) {
      throw std::invalid_argument("render mesh: index " + std::to_string(i) + " (triangle " +
                                  std::to_string(i / 3) + ") is " + std::to_string(indices[i]) + ", past the " +
                                  count_of(n, "vertices"));
    }
  }
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!std::isfinite(positions[i])) {
      throw std::invalid_argument("render mesh: vertex " + std::to_string(i / 3) + " has a non-finite position");
    }
  }
}

void RenderCamera::validate() const {
  require(width > 0 && height > 0,
          "render camera: image size " + std::to_string(width) + "x" + std::to_string(height) + " is empty");
  const PinholeIntrinsics& k = intrinsics;
  require(std::isfinite(k.fx) && std::isfinite(k.fy) && k.fx > 0 && k.fy > 0,
          "render camera: focal lengths fx " + std::to_string(k.fx) + ", fy " + std::to_string(k.fy) +
              " must be positive and finite");
  require(std::isfinite(k.cx) && std::isfinite(k.cy), "render camera: the principal point is not finite");
  require(std::isfinite(near_m) && std::isfinite(far_m) && near_m > 0 && far_m > near_m,
          "render camera: near " + std::to_string(near_m) + " m and far " + std::to_string(far_m) +
              " m must satisfy 0 < near < far");
  require(camera_to_world.allFinite(), "render camera: the camera-to-world pose is not finite");
  require(camera_to_world.row(3) == Eigen::RowVector4d(0, 0, 0, 1),
          "render camera: the camera-to-world pose's last row is not (0, 0, 0, 1)");
  const Eigen::Matrix3d r = camera_to_world.topLeftCorner<3, 3>();
  const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  require(off <= 1e-3 && r.determinant() > 0,
          "render camera: the camera-to-world rotation is not a rotation (R^T R off identity by " +
              std::to_string(off) + ", or a reflection)");
}

Eigen::Matrix4d RenderCamera::world_to_camera() const { return rigid_inverse(camera_to_world); }

void RenderedView::reset(uint32_t w, uint32_t h, bool triangles) {
  width = w;
  height = h;
  const size_t n = pixel_count();
  depth.assign(n, 0.0f);
  rgba.assign(4 * n, 0);
  label.assign(n, 0);
  instance.assign(n, 0);
  if (triangles) {
    triangle.assign(n, 0);
  } else {
    triangle.clear();
  }
}

}  // namespace semfuse::engine
