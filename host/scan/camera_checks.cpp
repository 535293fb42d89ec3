#include "host/scan/camera_checks.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

std::string number_text(double v) {
  std::ostringstream text;
  text.precision(6);
  text << v;
  return text.str();
}

}  // namespace

std::string why_not_rigid(const Eigen::Matrix4d& m, double max_translation) {
  if (!m.allFinite()) return "holds inf or NaN";
  const Eigen::RowVector4d last_row_error = m.row(3) - Eigen::RowVector4d(0, 0, 0, 1);
  if (last_row_error.cwiseAbs().maxCoeff() > kRigidTolerance) {
    return "its last row is not 0 0 0 1 (a projective transform)";
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double gram_error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (gram_error > kRigidTolerance) {
    return "its 3x3 part is not a rotation (R^T R differs from the identity by " + number_text(gram_error) +
           "; scaled, sheared or zero)";
  }
  if (r.determinant() < 0) return "it is mirrored (det R = -1)";
  const double t = m.topRightCorner<3, 1>().norm();
  if (t > max_translation) {
    return "its translation of " + number_text(t) + " m is past " + number_text(max_translation) + " m";
  }
  return "";
}

bool is_usable_pose(const Eigen::Matrix4d& camera_to_world) {
  return why_not_rigid(camera_to_world, kMaxPoseTranslation).empty();
}

void check_rigid_transform(const Eigen::Matrix4d& m, const std::string& context) {
  const std::string why = why_not_rigid(m, kMaxExtrinsicTranslation);
  if (!why.empty()) throw ScanError(context + ": not a rigid 4x4 transform: " + why);
}

void check_intrinsics_fit(const engine::PinholeIntrinsics& k, uint32_t width, uint32_t height,
                          const std::string& context) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  const double fx = k.fx, fy = k.fy, cx = k.cx, cy = k.cy;
  if (!std::isfinite(fx) || !std::isfinite(fy) || !(fx > 0) || !(fy > 0)) {
    throw ScanError(context + ": focal lengths fx " + number_text(fx) + ", fy " + number_text(fy) +
                    " are not positive numbers");
  }
  if (!(cx >= -0.5 && cx <= width - 0.5 && cy >= -0.5 && cy <= height - 0.5)) {
    throw ScanError(context + ": principal point (" + number_text(cx) + ", " + number_text(cy) +
                    ") lies outside the " + size + " image");
  }
  const double max_focal = kMaxFocalPerPixel * std::max(width, height);
  if (fx > max_focal || fy > max_focal) {
    throw ScanError(context + ": focal lengths fx " + number_text(fx) + ", fy " + number_text(fy) +
                    " are implausible for a " + size + " image (at most " + number_text(max_focal) + ")");
  }
  // The corner pixel farthest from the principal point has the widest ray.
  const double rx = std::max(cx, width - 1 - cx) / fx;
  const double ry = std::max(cy, height - 1 - cy) / fy;
  const double angle = std::atan(std::hypot(rx, ry)) * 180.0 / std::numbers::pi;
  if (angle > kMaxRayAngleDegrees) {
    throw ScanError(context + ": the " + size + " image's corner rays lie " + number_text(angle) +
                    " degrees off the optical axis (at most " + number_text(kMaxRayAngleDegrees) +
                    "): do the intrinsics belong to this image size?");
  }
}

void check_image_size(uint32_t width, uint32_t height, const std::string& what, const std::string& file) {
  if (width == 0 || height == 0 || uint64_t(width) * height > kMaxImagePixels) {
    throw ScanError(file + ": " + what + " size " + std::to_string(width) + "x" + std::to_string(height) +
                    " is not plausible (at most " + std::to_string(kMaxImagePixels) + " pixels)");
  }
}

void check_depth_shift(double depth_shift, const std::string& file) {
  if (!(depth_shift >= kMinDepthShift && depth_shift <= kMaxDepthShift)) {
    throw ScanError(file + ": depth shift " + number_text(depth_shift) + " (depth units per metre) is outside " +
                    number_text(kMinDepthShift) + " .. " + number_text(kMaxDepthShift) +
                    " (ScanNet's is 1000; corrupt header?)");
  }
}

}  // namespace semfuse::host
