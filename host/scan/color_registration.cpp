#include "host/scan/color_registration.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "engine/fusion/fusion_types.h"

namespace semfuse::host {
namespace {

bool same_intrinsics(const engine::PinholeIntrinsics& a, const engine::PinholeIntrinsics& b) {
  return a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy;
}

// Bilinear sample of an RGB8 image at (x, y), pixel centres at integers,
// coordinates clamped to the image so the border pixels extend outwards.
uint32_t sample_bilinear(const uint8_t* rgb, uint32_t width, uint32_t height, double x, double y) {
  x = std::clamp(x, 0.0, double(width - 1));
  y = std::clamp(y, 0.0, double(height - 1));
  const uint32_t x0 = static_cast<uint32_t>(x), y0 = static_cast<uint32_t>(y);
  const uint32_t x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
  const double ax = x - x0, ay = y - y0;
  const uint8_t* p00 = rgb + (size_t(y0) * width + x0) * 3;
  const uint8_t* p01 = rgb + (size_t(y0) * width + x1) * 3;
  const uint8_t* p10 = rgb + (size_t(y1) * width + x0) * 3;
  const uint8_t* p11 = rgb + (size_t(y1) * width + x1) * 3;
  uint32_t out = 0xFF000000u;
  for (int c = 0; c < 3; ++c) {
    const double top = p00[c] + ax * (p01[c] - p00[c]);
    const double bottom = p10[c] + ax * (p11[c] - p10[c]);
    const double v = top + ay * (bottom - top);
    out |= uint32_t(std::clamp(std::lround(v), 0L, 255L)) << (8 * c);
  }
  return out;
}

}  // namespace

ColorRegistration::ColorRegistration(const RigCamera& depth, const RigCamera& color) : depth_(depth), color_(color) {
  const Eigen::Matrix4d depth_to_color = color.camera_to_rig.inverse() * depth.camera_to_rig;
  rotation_ = depth_to_color.topLeftCorner<3, 3>();
  translation_ = depth_to_color.topRightCorner<3, 1>();
  identity_ = depth.width == color.width && depth.height == color.height &&
              same_intrinsics(depth.intrinsics, color.intrinsics) && depth.camera_to_rig == color.camera_to_rig;

  const engine::PinholeIntrinsics& kd = depth.intrinsics;
  const engine::PinholeIntrinsics& kc = color.intrinsics;
  ray_x_.resize(depth.width);
  plain_u_.resize(depth.width);
  for (uint32_t u = 0; u < depth.width; ++u) {
    ray_x_[u] = (u - double(kd.cx)) / kd.fx;
    plain_u_[u] = kc.fx * ray_x_[u] + kc.cx;
  }
  ray_y_.resize(depth.height);
  plain_v_.resize(depth.height);
  for (uint32_t v = 0; v < depth.height; ++v) {
    ray_y_[v] = (v - double(kd.cy)) / kd.fy;
    plain_v_[v] = kc.fy * ray_y_[v] + kc.cy;
  }
}

std::vector<uint32_t> ColorRegistration::apply(const uint8_t* rgb, const uint16_t* depth, float depth_unit) const {
  const size_t pixels = size_t(depth_.width) * depth_.height;
  if (identity_) return engine::pack_rgba(rgb, pixels);
  const engine::PinholeIntrinsics& kc = color_.intrinsics;
  std::vector<uint32_t> out(pixels);
  for (uint32_t v = 0; v < depth_.height; ++v) {
    for (uint32_t u = 0; u < depth_.width; ++u) {
      const size_t i = size_t(v) * depth_.width + u;
      double uc = plain_u_[u], vc = plain_v_[v];
      if (depth[i] != 0) {
        const double z = depth[i] * double(depth_unit);
        const Eigen::Vector3d p = rotation_ * Eigen::Vector3d(ray_x_[u] * z, ray_y_[v] * z, z) + translation_;
        // A point behind the colour camera has no colour; keep the ray's.
        if (p.z() > 0) {
          uc = kc.fx * p.x() / p.z() + kc.cx;
          vc = kc.fy * p.y() / p.z() + kc.cy;
        }
      }
      out[i] = sample_bilinear(rgb, color_.width, color_.height, uc, vc);
    }
  }
  return out;
}

}  // namespace semfuse::host
