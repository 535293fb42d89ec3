#pragma once
// The simulated cameras' model: pinhole intrinsics and the look-at pose that
// every simulated camera path is built from (the analytic scenes' handheld
// trajectory, `semfuse synth`'s walk through its room, the tests' cameras).
//
// Poses are camera-to-world; the camera frame is OpenCV's (x right, y down,
// z forward), the world's z is up.

#include <Eigen/Core>

namespace semfuse::simulation {

// Pinhole intrinsics: pixel (u, v) has its centre at integer coordinates,
// u = fx * x / z + cx, v = fy * y / z + cy, camera frame x right, y down, z forward.
struct PinholeCamera {
  int width = 640, height = 480;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;

  // Square pixels, principal point at the image centre ((w-1)/2, (h-1)/2).
  static PinholeCamera with_fov(int width, int height, double hfov_deg);

  // Direction through pixel (u, v) in the camera frame, scaled so that z = 1.
  Eigen::Vector3d ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const {
    return {fx * p_cam.x() / p_cam.z() + cx, fy * p_cam.y() / p_cam.z() + cy};
  }
  Eigen::Matrix3d K() const;
};

// Camera-to-world pose at `eye` looking at `target`, image "up" towards +z
// (the camera's x axis level with the floor). Looking straight up or down,
// where that is undefined, the x axis is forward x world y.
Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

}  // namespace semfuse::simulation
