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

namespace semfuse::simulation {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;

// Uniform in [0, 1) and a standard normal from the raw 64-bit stream, so the
// numbers do not depend on a standard library's distribution code.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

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

std::vector<Matrix4d> handheld_trajectory(const AnalyticScene& scene, int frames, uint64_t seed) {
  std::vector<Matrix4d> poses;
  if (frames <= 0) return poses;
  std::mt19937_64 rng(seed);
  auto phase = [&]() { return 2.0 * kPi * uniform01(rng); };
  const double p0 = phase(), p1 = phase(), p2 = phase(), p3 = phase(), p4 = phase(), p5 = phase();

  // Hand shake: two sinusoids per axis at 1-3.5 Hz for a 30 Hz camera.
  struct Wave {
    double amp, freq, ph;
  };
  std::vector<Wave> shake[6];
  for (int a = 0; a < 6; ++a) {
    const double amp = a < 3 ? 0.003 : 0.3 * kPi / 180.0;  // metres, radians
    shake[a].push_back({amp, 1.0 + uniform01(rng), phase()});
    shake[a].push_back({0.5 * amp, 2.5 + uniform01(rng), phase()});
  }
  auto shake_at = [&](int a, double time) {
    double s = 0.0;
    for (const Wave& wv : shake[a]) s += wv.amp * std::sin(2.0 * kPi * wv.freq * time + wv.ph);
    return s;
  };

  poses.reserve(static_cast<size_t>(frames));
  for (int i = 0; i < frames; ++i) {
    const double s = 2.0 * kPi * i / frames;  // one closed loop over the sequence
    Vector3d eye, target;
    if (const auto& room = scene.room_interior()) {
      const Vector3d c = room->center(), size = room->sizes();
      const double floor_z = room->min().z();
      const double wobble = 1.0 + 0.10 * std::sin(2.0 * s + p1) + 0.05 * std::sin(3.0 * s + p2);
      const double ang = s + p0;
      eye = Vector3d(c.x() + wobble * 0.26 * size.x() * std::cos(ang), c.y() + wobble * 0.26 * size.y() * std::sin(ang),
                     std::min(floor_z + 1.5 + 0.18 * std::sin(2.0 * s + p3), room->max().z() - 0.5));
      // Look across the middle at the far half of the room, panning left and right.
      const double look = ang + kPi + 0.5 * std::sin(2.0 * s + p4);
      target = Vector3d(c.x() + 0.2 * size.x() * std::cos(look), c.y() + 0.2 * size.y() * std::sin(look),
                        floor_z + 0.35 + 0.15 * std::sin(3.0 * s + p5));
      // Keep clear of everything: pull towards the room's middle if needed.
      for (int k = 0; k < 40 && scene.signed_distance(eye) < 0.5; ++k) {
        eye.x() = c.x() + 0.95 * (eye.x() - c.x());
        eye.y() = c.y() + 0.95 * (eye.y() - c.y());
      }
    } else {
      const Eigen::AlignedBox3d b = scene.bounds();
      const Vector3d c = b.center();
      const double r = std::max(0.5 * b.diagonal().norm(), 1e-3);
      const double elev = 0.35 + 0.15 * std::sin(2.0 * s + p1);
      eye = c + 2.5 * r * Vector3d(std::cos(s + p0) * std::cos(elev), std::sin(s + p0) * std::cos(elev), std::sin(elev));
      target = c + 0.1 * r * Vector3d(std::sin(2.0 * s + p2), std::sin(3.0 * s + p3), std::sin(s + p4));
    }
    Matrix4d pose = look_at(eye, target);
    const double time = i / 30.0;
    Matrix4d jitter = Matrix4d::Identity();
    jitter.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(shake_at(3, time), Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(shake_at(4, time), Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(shake_at(5, time), Vector3d::UnitZ()))
                                       .toRotationMatrix();
    jitter.topRightCorner<3, 1>() = Vector3d(shake_at(0, time), shake_at(1, time), shake_at(2, time));
    pose = pose * jitter;
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace semfuse::simulation
