#include "host/synth/sensor_model.h"

#include <algorithm>
#include <cmath>

namespace semfuse::host::synth {

using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Camera-frame point of pixel (u, v), or zero where there is no depth.
Vector3d back_project(const CleanView& view, int u, int v) {
  const float z = view.depth[static_cast<size_t>(v) * view.width + u];
  const auto& k = view.intrinsics;
  return Vector3d((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
}

// Surface normal at (u, v) from the depth image's central differences
// (one-sided at borders and next to holes), in the camera frame, facing the
// camera. Zero when no neighbour pair exists.
Vector3d depth_normal(const CleanView& view, int u, int v) {
  const Vector3d p = back_project(view, u, v);
  const auto neighbour = [&](int du, int dv) -> Vector3d {
    const int x = u + du, y = v + dv;
    if (x < 0 || y < 0 || x >= static_cast<int>(view.width) || y >= static_cast<int>(view.height)) return p;
    const Vector3d q = back_project(view, x, y);
    // A neighbour across a depth edge says nothing about this surface.
    if (q.z() <= 0.0 || std::abs(q.z() - p.z()) > 0.05 * p.z()) return p;
    return q;
  };
  const Vector3d dx = neighbour(1, 0) - neighbour(-1, 0);
  const Vector3d dy = neighbour(0, 1) - neighbour(0, -1);
  Vector3d n = dx.cross(dy);
  if (n.norm() < 1e-12) return Vector3d::Zero();
  n.normalize();
  return n.dot(p) > 0.0 ? -n : n;
}

bool on_depth_edge(const CleanView& view, int u, int v) {
  const float z = view.depth[static_cast<size_t>(v) * view.width + u];
  const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const int x = u + du[k], y = v + dv[k];
    if (x < 0 || y < 0 || x >= static_cast<int>(view.width) || y >= static_cast<int>(view.height)) continue;
    const float q = view.depth[static_cast<size_t>(y) * view.width + x];
    if (q <= 0.0f || std::abs(q - z) > 0.04f + 0.03f * z) return true;
  }
  return false;
}

double fract(double x) { return x - std::floor(x); }

// A value in [0, 1) for an integer lattice cell: cheap, stable value noise.
double cell_hash(int64_t x, int64_t y, int64_t z) {
  uint64_t h = static_cast<uint64_t>(x) * 0x9E3779B185EBCA87ull ^ static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
               static_cast<uint64_t>(z) * 0x165667B19E3779F9ull;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

// The texture's brightness factor at world point p.
double texture_factor(const SynthObject& o, const Vector3d& p) {
  const double s = std::max(o.texture_scale, 0.005f);
  switch (o.texture) {
    case Texture::kPlain:
      return 1.0;
    case Texture::kStripes:
      return fract((p.x() + p.y()) / s) < 0.5 ? 1.0 : 0.78;
    case Texture::kChecker: {
      const int64_t parity = static_cast<int64_t>(std::floor(p.x() / s) + std::floor(p.y() / s) + std::floor(p.z() / s));
      return (parity & 1) ? 1.0 : 0.62;
    }
    case Texture::kGrain:
      return 0.88 + 0.12 * std::sin(2.0 * kPi * (p.x() + p.y() + 0.35 * std::sin(9.0 * p.z())) / s);
    case Texture::kSpeckle:
      return 0.9 + 0.1 * cell_hash(static_cast<int64_t>(std::floor(p.x() / s)), static_cast<int64_t>(std::floor(p.y() / s)),
                                   static_cast<int64_t>(std::floor(p.z() / s)));
  }
  return 1.0;
}

}  // namespace

std::vector<uint16_t> simulate_depth(const CleanView& view, const DepthSensorModel& model, Random& rng) {
  std::vector<uint16_t> out(static_cast<size_t>(view.width) * view.height, 0);
  const double cos_start = std::cos(model.grazing_start * kPi / 180.0);
  const double cos_end = std::cos(model.grazing_end * kPi / 180.0);
  for (int v = 0; v < static_cast<int>(view.height); ++v) {
    for (int u = 0; u < static_cast<int>(view.width); ++u) {
      const size_t i = static_cast<size_t>(v) * view.width + u;
      double z = view.depth[i];
      if (z <= 0.0 || z < model.min_range || z > model.max_range) continue;
      if (model.enabled) {
        // Draw every random number for every pixel, so one pixel's outcome
        // never shifts the stream for the rest of the image.
        const double r_drop = rng.uniform(), r_edge = rng.uniform(), r_graze = rng.uniform(), noise = rng.normal();
        if (r_drop < model.dropout) continue;
        if (on_depth_edge(view, u, v) && r_edge < model.edge_drop) continue;
        const Vector3d n = depth_normal(view, u, v);
        const Vector3d ray = back_project(view, u, v).normalized();
        const double incidence = n.isZero() ? 1.0 : std::abs(n.dot(ray));
        if (incidence < cos_start) {
          const double p_hole = std::clamp((cos_start - incidence) / (cos_start - cos_end), 0.0, 1.0);
          if (r_graze < p_hole) continue;
        }
        const double zz = std::max(z - 0.4, 0.0);
        z += noise * (0.0012 + 0.0019 * zz * zz);
        const double disparity = model.baseline_focal / z;
        z = model.baseline_focal / (std::round(disparity / model.disparity_step) * model.disparity_step);
      }
      const double mm = std::round(z * 1000.0);
      if (mm > 0.0 && mm < 65535.0) out[i] = static_cast<uint16_t>(mm);
    }
  }
  return out;
}

std::vector<uint8_t> simulate_color(const CleanView& view, const SynthRoom& room, bool noise, Random& rng) {
  std::vector<uint8_t> out(static_cast<size_t>(view.width) * view.height * 3, 0);
  const Eigen::Matrix3d rot = view.camera_to_world.topLeftCorner<3, 3>();
  const Vector3d eye = view.camera_to_world.block<3, 1>(0, 3);
  const Vector3d light(0.5 * room.size.x(), 0.5 * room.size.y(), room.size.z() - 0.2);
  for (int v = 0; v < static_cast<int>(view.height); ++v) {
    for (int u = 0; u < static_cast<int>(view.width); ++u) {
      const size_t i = static_cast<size_t>(v) * view.width + u;
      const double r_noise[3] = {rng.normal(), rng.normal(), rng.normal()};
      const uint16_t inst = view.instances[i];
      if (view.depth[i] <= 0.0f || inst == 0 || inst > room.objects.size()) continue;
      const Vector3d p = rot * back_project(view, u, v) + eye;
      Vector3d n = rot * depth_normal(view, u, v);
      if (n.isZero()) n = (eye - p).normalized();
      const Vector3d to_light = light - p;
      const double dist = to_light.norm();
      const double lambert = std::max(0.0, n.dot(to_light / dist));
      // Ambient plus a ceiling light falling off gently with distance, and a
      // little vignetting towards the image corners.
      const double du = (u - 0.5 * view.width) / view.width, dv = (v - 0.5 * view.height) / view.height;
      const double shade = (0.35 + 0.75 * lambert / (1.0 + 0.08 * dist * dist)) * (1.0 - 0.35 * (du * du + dv * dv));
      const double tex = texture_factor(room.objects[inst - 1], p);
      for (int c = 0; c < 3; ++c) {
        double value = static_cast<double>(view.albedo[4 * i + c]) * tex * shade;
        if (noise) value += 2.0 * r_noise[c];
        out[3 * i + c] = static_cast<uint8_t>(std::clamp(std::round(value), 0.0, 255.0));
      }
    }
  }
  return out;
}

}  // namespace semfuse::host::synth
