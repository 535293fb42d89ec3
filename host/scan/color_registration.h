#pragma once
// Colour registered to the depth image. An RGB-D rig's colour camera usually
// has its own resolution, intrinsics and pose on the rig (ScanNet: 1296x968
// colour beside 640x480 depth), while fusion wants one colour per depth
// pixel. For every depth pixel with a measurement, the 3D point it sees is
// mapped into the colour camera and the colour image is sampled there
// (bilinear, clamped at the borders); a pixel without depth has no point, so
// it takes the colour along the same viewing ray (intrinsics only). Where
// both cameras have one rig pose, every point of a ray maps to one colour
// pixel, and registration is a resampling separable in columns and rows.
//
// Colour much finer than depth (ScanNet's is 2x finer) need not be decoded
// at full size: color_reduction_for says by how much a JPEG decoder may
// shrink it (libjpeg's DCT scaling) with colour still at least as fine as
// depth, and reduced_camera what camera the shrunk image is from.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "engine/camera/pinhole.h"

namespace semfuse::host {

// One camera of the rig: pinhole intrinsics and the camera-to-rig transform
// (ScanNet's "extrinsic"; identity for both cameras in ScanNet's own files).
struct RigCamera {
  uint32_t width = 0, height = 0;
  engine::PinholeIntrinsics intrinsics;
  Eigen::Matrix4d camera_to_rig = Eigen::Matrix4d::Identity();
};

// The largest of 1, 2, 4 and 8 that leaves the colour image, each side
// divided by it and rounded up, at least as large as the depth image.
uint32_t color_reduction_for(const RigCamera& color, const RigCamera& depth);

// `color` seen through an image of ceil(width / reduction) x
// ceil(height / reduction) pixels, each covering reduction x reduction of
// the original: focal lengths divided by it, principal point moved with
// the pixel centres ((c + 0.5) / reduction - 0.5), the same rig pose.
RigCamera reduced_camera(const RigCamera& color, uint32_t reduction);

class ColorRegistration {
 public:
  // Extrinsics must be invertible (host/scan/matrix_file.h checks them).
  ColorRegistration(const RigCamera& depth, const RigCamera& color);

  // True when colour pixels already are depth pixels (same size, intrinsics
  // and rig pose): apply() then only repacks, bit for bit.
  bool is_identity() const { return identity_; }

  // rgb: the colour image, width*height*3 bytes R G B; depth: the depth
  // image in units of `depth_unit` metres (0 = none). Returns RGBA8 words
  // (R in the low byte) at depth resolution.
  std::vector<uint32_t> apply(const uint8_t* rgb, const uint16_t* depth, float depth_unit) const;

 private:
  // One axis of a depth-independent mapping: for each depth pixel column
  // (or row), the two colour pixels it lies between and the second's
  // weight in 1/256.
  struct Taps {
    std::vector<uint32_t> first, second, weight;
  };
  std::vector<uint32_t> apply_separable(const uint8_t* rgb) const;

  RigCamera depth_, color_;
  bool identity_ = false;
  // True when both cameras share the rig pose (ScanNet's files, synth's
  // scans): a depth pixel's colour then lies on its ray whatever the depth,
  // and colour column and row depend on the depth column and row alone.
  bool separable_ = false;
  Taps columns_, rows_;
  Eigen::Matrix3d rotation_;     // depth camera to colour camera
  Eigen::Vector3d translation_;
  // The depth pixel's ray (x/z, y/z) per column and row, and where the same
  // ray lands in the colour image when no depth gives a point.
  std::vector<double> ray_x_, ray_y_;
  std::vector<double> plain_u_, plain_v_;
};

}  // namespace semfuse::host
