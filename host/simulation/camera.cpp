#include "host/simulation/camera.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace semfuse::simulation {

using Eigen::Matrix4d;
using Eigen::Vector3d;

PinholeCamera PinholeCamera::with_fov(int width, int height, double hfov_deg) {
  if (width <= 0 || height <= 0) throw std::invalid_argument("PinholeCamera: image size must be positive");
  if (!(hfov_deg > 0.0 && hfov_deg < 180.0)) throw std::invalid_argument("PinholeCamera: hfov must be in (0, 180)");
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * hfov_deg * std::numbers::pi / 180.0);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Matrix4d look_at(const Vector3d& eye, const Vector3d& target) {
  const Vector3d forward = (target - eye).normalized();
  Vector3d right = forward.cross(Vector3d::UnitZ());
  if (right.norm() < 1e-6) right = forward.cross(Vector3d::UnitY());  // looking straight up or down
  right.normalize();
  const Vector3d down = forward.cross(right);
  Matrix4d T = Matrix4d::Identity();
  T.block<3, 1>(0, 0) = right;
  T.block<3, 1>(0, 1) = down;
  T.block<3, 1>(0, 2) = forward;
  T.block<3, 1>(0, 3) = eye;
  return T;
}

}  // namespace semfuse::simulation
