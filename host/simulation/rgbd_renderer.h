#pragma once
// A CPU ray-cast RGB-D camera for analytic scenes (analytic_scene.h): exact
// depth plus an optional structured-light sensor model (Kinect-style axial
// noise growing with depth and incidence angle, grazing-angle and depth-edge
// holes, random dropouts, a working range) and Lambertian colour from a
// fixed light. The poses come from camera.h and handheld_trajectory.h;
// rgbd_scan_writer.h writes the frames as a scan folder. No OpenCV here:
// semfuse_simulation.
//
// Depth is uint16 millimetres along the optical axis (z, not ray length),
// 0 = no measurement. Poses are camera-to-world; the camera frame is
// OpenCV's (x right, y down, z forward). Same scene, camera, pose, noise and
// seed give the same bytes, whatever the thread count.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/simulation/analytic_scene.h"
#include "host/simulation/camera.h"

namespace semfuse::simulation {

struct DepthNoise {
  bool enabled = false;  // false: exact depth (only rounded to mm), nothing dropped

  // Axial (z) standard deviation in metres at depth z and incidence angle
  // theta (between the view ray and the surface normal): Nguyen, Izadi and
  // Lovell 2012, sigma = 0.0012 + 0.0019 (z - 0.4)^2 + 0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2.
  double axial_sigma(double z, double theta_rad = 0.0) const;
  double axial_base = 0.0012;       // metres
  double axial_quadratic = 0.0019;  // metres per (metre - 0.4)^2
  double axial_angle = 0.0001;      // metres * sqrt(metre), the incidence term's scale

  double grazing_dropout_deg = 80.0;  // no depth where the ray meets the surface beyond this angle from its normal
  bool edge_dropout = true;           // holes on both sides of a depth discontinuity
  double edge_jump_m = 0.04;          // a discontinuity: a 4-neighbour differs by more than
  double edge_jump_per_m = 0.03;      //   edge_jump_m + edge_jump_per_m * z (or has no surface)
  double dropout_rate = 0.0;          // random missing pixels, probability per pixel
  double min_range_m = 0.35;          // z outside [min, max] reads 0
  double max_range_m = 5.0;

  static DepthNoise kinect_like() {
    DepthNoise n;
    n.enabled = true;
    n.dropout_rate = 0.005;
    return n;
  }
};

struct RgbdFrame {
  int width = 0, height = 0;
  std::vector<uint16_t> depth_mm;    // width * height, row-major
  std::vector<uint8_t> rgb;          // width * height * 3, R G B
  std::vector<uint16_t> object_ids;  // width * height: the object seen (0 = nothing), ignoring depth holes
  Eigen::Matrix4d camera_to_world = Eigen::Matrix4d::Identity();
};

// Lambertian shading of an albedo at a normal: ambient plus a fixed light
// from above; view-independent, so every view sees the same colour.
Eigen::Vector3d shade(const Eigen::Vector3d& albedo, const Eigen::Vector3d& normal);

// threads 0: std::thread::hardware_concurrency(). The noise comes from one
// std::mt19937_64 seeded with `seed`, drawn in pixel order after the ray cast.
RgbdFrame render_rgbd(const AnalyticScene& scene, const PinholeCamera& camera, const Eigen::Matrix4d& camera_to_world,
                      const DepthNoise& noise, uint64_t seed, int threads = 0);

// A seed for frame `index` of a sequence from one sequence seed (splitmix64).
uint64_t frame_seed(uint64_t sequence_seed, uint64_t index);

}  // namespace semfuse::simulation
