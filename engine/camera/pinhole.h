#pragma once
// The pinhole camera every engine stage that projects or rasterises shares:
// its intrinsics, and the pose arithmetic the TSDF integration
// (engine/fusion) and the renderer (engine/render) must do identically, so a
// surface the renderer draws at a pixel is the one the integration projects
// there.
//
// Conventions:
// - camera frame x right, y down, z forward; poses are camera-to-world 4x4
//   matrices [R | t] (ScanNet's convention);
// - pixel (u, v) has its centre at u = fx * x / z + cx, v = fy * y / z + cy
//   exactly on integers (u = 0 is the centre of the first column), so a
//   point projecting to u = 3.4 lies in pixel 3, as integrate_tsdf.comp's
//   rounding to the nearest pixel has it.

#include <Eigen/Core>

namespace semfuse::engine {

struct PinholeIntrinsics {
  float fx = 0, fy = 0, cx = 0, cy = 0;  // pixel centres at integer coordinates
};

// The inverse of a rigid pose: [R^T | -R^T t], the exact transpose of the
// rotation rather than a general inverse.
inline Eigen::Matrix4d rigid_inverse(const Eigen::Matrix4d& pose) {
  Eigen::Matrix4d inverse = Eigen::Matrix4d::Identity();
  inverse.topLeftCorner<3, 3>() = pose.topLeftCorner<3, 3>().transpose();
  inverse.topRightCorner<3, 1>() = -inverse.topLeftCorner<3, 3>() * pose.topRightCorner<3, 1>();
  return inverse;
}

}  // namespace semfuse::engine
