#include "host/simulation/rgbd_renderer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include "host/simulation/random_draws.h"

namespace semfuse::simulation {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;

// A standard normal by Box-Muller from uniform01 (random_draws.h), the
// second value of each pair kept for the next call.
double standard_normal(std::mt19937_64& rng, double* spare, bool* has_spare) {
  if (*has_spare) {
    *has_spare = false;
    return *spare;
  }
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]
  const double u2 = uniform01(rng);
  const double r = std::sqrt(-2.0 * std::log(u1));
  *spare = r * std::sin(2.0 * kPi * u2);
  *has_spare = true;
  return r * std::cos(2.0 * kPi * u2);
}

uint8_t to_byte(double v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

uint16_t to_depth_mm(double z) {
  const double mm = std::round(z * 1000.0);
  if (!(mm >= 1.0 && mm <= 65535.0)) return 0;
  return static_cast<uint16_t>(mm);
}

int thread_count(int requested, int rows) {
  int n = requested > 0 ? requested : static_cast<int>(std::thread::hardware_concurrency());
  return std::clamp(n, 1, std::max(1, rows));
}

}  // namespace

double DepthNoise::axial_sigma(double z, double theta_rad) const {
  const double theta = std::clamp(theta_rad, 0.0, 89.0 * kPi / 180.0);
  const double q = theta / (0.5 * kPi - theta);
  return axial_base + axial_quadratic * (z - 0.4) * (z - 0.4) + axial_angle / std::sqrt(std::max(z, 1e-3)) * q * q;
}

Vector3d shade(const Vector3d& albedo, const Vector3d& normal) {
  static const Vector3d light = Vector3d(0.3, -0.4, 1.0).normalized();
  const double lit = 0.35 + 0.65 * std::max(0.0, normal.dot(light));
  return albedo * lit;
}

uint64_t frame_seed(uint64_t sequence_seed, uint64_t index) {
  uint64_t z = sequence_seed + 0x9E3779B97F4A7C15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

RgbdFrame render_rgbd(const AnalyticScene& scene, const PinholeCamera& cam, const Matrix4d& camera_to_world,
                      const DepthNoise& noise, uint64_t seed, int threads) {
  if (cam.width <= 0 || cam.height <= 0) throw std::invalid_argument("render_rgbd: empty image");
  const int w = cam.width, h = cam.height;
  const size_t n = static_cast<size_t>(w) * h;
  RgbdFrame f;
  f.width = w;
  f.height = h;
  f.camera_to_world = camera_to_world;
  f.depth_mm.assign(n, 0);
  f.rgb.assign(n * 3, 0);
  f.object_ids.assign(n, 0);

  const Matrix3d R = camera_to_world.topLeftCorner<3, 3>();
  const Vector3d eye = camera_to_world.topRightCorner<3, 1>();
  std::vector<double> z(n, 0.0);          // exact depth, 0 where no surface
  std::vector<double> cos_incidence(n, 0.0);

  // Ray cast: every pixel is a pure function of its coordinates, so rows can
  // go to any thread in any order.
  std::atomic<int> next_row{0};
  auto work = [&]() {
    for (int v; (v = next_row.fetch_add(1)) < h;) {
      for (int u = 0; u < w; ++u) {
        const Vector3d dc = cam.ray(u, v);
        const Vector3d dw = R * dc;
        const auto hit = scene.intersect(eye, dw);
        if (!hit) continue;
        const size_t i = static_cast<size_t>(v) * w + u;
        z[i] = hit->t / dc.norm();
        cos_incidence[i] = -hit->normal.dot(dw.normalized());
        f.object_ids[i] = static_cast<uint16_t>(hit->object_id);
        const Vector3d c = shade(hit->albedo, hit->normal);
        for (int k = 0; k < 3; ++k) f.rgb[3 * i + k] = to_byte(c[k]);
      }
    }
  };
  const int nt = thread_count(threads, h);
  std::vector<std::thread> pool;
  for (int t = 1; t < nt; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();

  if (!noise.enabled) {
    for (size_t i = 0; i < n; ++i) f.depth_mm[i] = z[i] > 0.0 ? to_depth_mm(z[i]) : 0;
    return f;
  }

  // Sensor model, in pixel order from one generator: deterministic.
  std::mt19937_64 rng(seed);
  double spare = 0.0;
  bool has_spare = false;
  const double cos_grazing = std::cos(noise.grazing_dropout_deg * kPi / 180.0);
  auto jump = [&](size_t a, size_t b) {
    if (z[b] <= 0.0) return true;
    return std::abs(z[a] - z[b]) > noise.edge_jump_m + noise.edge_jump_per_m * std::min(z[a], z[b]);
  };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (noise.dropout_rate > 0.0 && uniform01(rng) < noise.dropout_rate) continue;
      const double zi = z[i];
      if (zi <= 0.0) continue;
      if (zi < noise.min_range_m || zi > noise.max_range_m) continue;
      if (cos_incidence[i] < cos_grazing) continue;
      if (noise.edge_dropout && ((u > 0 && jump(i, i - 1)) || (u + 1 < w && jump(i, i + 1)) ||
                                 (v > 0 && jump(i, i - w)) || (v + 1 < h && jump(i, i + w))))
        continue;
      const double theta = std::acos(std::clamp(cos_incidence[i], -1.0, 1.0));
      const double g = standard_normal(rng, &spare, &has_spare);
      f.depth_mm[i] = to_depth_mm(zi + noise.axial_sigma(zi, theta) * g);
    }
  }
  return f;
}

}  // namespace semfuse::simulation
