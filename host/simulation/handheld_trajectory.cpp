#include "host/simulation/handheld_trajectory.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "host/simulation/camera.h"
#include "host/simulation/random_draws.h"

namespace semfuse::simulation {

using Eigen::Matrix4d;
using Eigen::Vector3d;

namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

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
