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

uint32_t color_reduction_for(const RigCamera& color, const RigCamera& depth) {
  uint32_t reduction = 1;
  while (reduction < 8) {
    const uint32_t next = 2 * reduction;
    if ((color.width + next - 1) / next < depth.width || (color.height + next - 1) / next < depth.height) break;
    reduction = next;
  }
  return reduction;
}

RigCamera reduced_camera(const RigCamera& color, uint32_t reduction) {
  // Unreduced, the very camera: (c + 0.5) - 0.5 need not give c back in
  // floats, and equal cameras must stay equal (ColorRegistration::is_identity).
  if (reduction == 1) return color;
  RigCamera out = color;
  const float r = static_cast<float>(reduction);
  out.width = (color.width + reduction - 1) / reduction;
  out.height = (color.height + reduction - 1) / reduction;
  out.intrinsics.fx = color.intrinsics.fx / r;
  out.intrinsics.fy = color.intrinsics.fy / r;
  out.intrinsics.cx = (color.intrinsics.cx + 0.5f) / r - 0.5f;
  out.intrinsics.cy = (color.intrinsics.cy + 0.5f) / r - 0.5f;
  return out;
}

ColorRegistration::ColorRegistration(const RigCamera& depth, const RigCamera& color) : depth_(depth), color_(color) {
  const Eigen::Matrix4d depth_to_color = color.camera_to_rig.inverse() * depth.camera_to_rig;
  rotation_ = depth_to_color.topLeftCorner<3, 3>();
  translation_ = depth_to_color.topRightCorner<3, 1>();
  identity_ = depth.width == color.width && depth.height == color.height &&
              same_intrinsics(depth.intrinsics, color.intrinsics) && depth.camera_to_rig == color.camera_to_rig;
  separable_ = depth.camera_to_rig == color.camera_to_rig;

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
  const auto taps = [](const std::vector<double>& at, uint32_t size) {
    Taps t;
    for (const double p : at) {
      const double x = std::clamp(p, 0.0, double(size - 1));
      const uint32_t x0 = static_cast<uint32_t>(x);
      t.first.push_back(x0);
      t.second.push_back(std::min(x0 + 1, size - 1));
      t.weight.push_back(static_cast<uint32_t>(std::lround((x - x0) * 256.0)));
    }
    return t;
  };
  if (separable_) {
    columns_ = taps(plain_u_, color.width);
    rows_ = taps(plain_v_, color.height);
  }
}

// Bilinear in fixed point, weights in 1/256 along each axis: each depth
// row blends its two colour rows once (contiguous, so it vectorises), then
// each depth pixel blends two samples of that; one rounding at the end.
std::vector<uint32_t> ColorRegistration::apply_separable(const uint8_t* rgb) const {
  std::vector<uint32_t> out(size_t(depth_.width) * depth_.height);
  uint32_t* dst = out.data();
  const size_t stride = size_t(color_.width) * 3;
  std::vector<uint16_t> blended(stride);
  for (uint32_t v = 0; v < depth_.height; ++v) {
    const uint8_t* top = rgb + rows_.first[v] * stride;
    const uint8_t* bottom = rgb + rows_.second[v] * stride;
    const uint16_t wy = static_cast<uint16_t>(rows_.weight[v]), wt = static_cast<uint16_t>(256 - wy);
    for (size_t i = 0; i < stride; ++i) blended[i] = static_cast<uint16_t>(top[i] * wt + bottom[i] * wy);
    for (uint32_t u = 0; u < depth_.width; ++u) {
      const uint16_t* a = blended.data() + columns_.first[u] * 3;
      const uint16_t* b = blended.data() + columns_.second[u] * 3;
      const uint32_t wx = columns_.weight[u], wl = 256 - wx;
      const uint32_t r = (a[0] * wl + b[0] * wx + 32768u) >> 16;
      const uint32_t g = (a[1] * wl + b[1] * wx + 32768u) >> 16;
      const uint32_t bl = (a[2] * wl + b[2] * wx + 32768u) >> 16;
      *dst++ = 0xFF000000u | (bl << 16) | (g << 8) | r;
    }
  }
  return out;
}

std::vector<uint32_t> ColorRegistration::apply(const uint8_t* rgb, const uint16_t* depth, float depth_unit) const {
  const size_t pixels = size_t(depth_.width) * depth_.height;
  if (identity_) return engine::pack_rgba(rgb, pixels);
  if (separable_) return apply_separable(rgb);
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
