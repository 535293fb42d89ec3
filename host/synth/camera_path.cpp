#include "host/synth/camera_path.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "host/simulation/camera.h"
#include "host/synth/random.h"

namespace semfuse::host::synth {

using Eigen::Matrix4d;
using Eigen::Vector3d;

namespace {
constexpr double kPi = 3.14159265358979323846;

// A sum of a few sinusoids: smooth, non-repeating enough for a walk.
struct Wobble {
  double amp[3], freq[3], phase[3];
  Wobble(Random& rng, double amplitude, double base_freq) {
    for (int k = 0; k < 3; ++k) {
      amp[k] = amplitude / (k + 1);
      freq[k] = base_freq * (1.0 + k) * rng.uniform(0.8, 1.25);
      phase[k] = rng.uniform(0.0, 2.0 * kPi);
    }
  }
  double operator()(double t) const {
    double s = 0.0;
    for (int k = 0; k < 3; ++k) s += amp[k] * std::sin(2.0 * kPi * freq[k] * t + phase[k]);
    return s;
  }
};

bool inside_obstacle(const SynthRoom& room, const Vector3d& p, double clearance) {
  for (const auto& box : room.obstacles) {
    const Eigen::Vector3f q = p.cast<float>();
    if (box.exteriorDistance(q) < clearance) return true;
  }
  return false;
}
}  // namespace

std::vector<Matrix4d> handheld_path(const SynthRoom& room, int frames, uint64_t seed) {
  std::vector<Matrix4d> poses;
  if (frames <= 0) return poses;
  Random rng(seed);
  const Vector3d size = room.size.cast<double>();
  const Vector3d centre(0.5 * size.x(), 0.5 * size.y(), 0.0);
  // Long scans walk several loops (ScanNet's run 1,000-3,000 frames at 30 Hz).
  const int loops = std::max(1, frames / 700);
  const double direction = rng.chance(0.5) ? 1.0 : -1.0;
  const double start = rng.uniform(0.0, 2.0 * kPi);
  // Frequencies are in cycles per scan.
  const Wobble radius(rng, 0.12, 1.5 * loops), height(rng, 0.12, 2.0 * loops), pan(rng, 1.1, 3.0 * loops),
      tilt(rng, 0.25, 2.5 * loops);
  // Hand shake at 1-3 Hz for a 30 Hz camera: a few millimetres and a fraction
  // of a degree.
  const double seconds = frames / 30.0;
  const Wobble shake_x(rng, 0.004, 1.2 * seconds), shake_y(rng, 0.004, 1.1 * seconds), shake_r(rng, 0.004, 1.3 * seconds);

  poses.reserve(static_cast<size_t>(frames));
  for (int i = 0; i < frames; ++i) {
    const double t = static_cast<double>(i) / frames;  // 0 .. 1 over the scan
    const double angle = start + direction * 2.0 * kPi * loops * t;
    const double r = 0.24 + radius(t);
    Vector3d eye(centre.x() + r * size.x() * std::cos(angle), centre.y() + r * size.y() * std::sin(angle),
                 std::min(1.4 + height(t), size.z() - 0.4));
    // Look out at the nearer walls and the furniture along them (1.5-3 m
    // away, as someone scanning a room does), panning well to either side
    // so the middle of the room is seen too.
    const double look = angle + pan(t);
    Vector3d target(eye.x() + 2.0 * std::cos(look), eye.y() + 2.0 * std::sin(look), 0.7 + tilt(t));
    // Keep clear of tall furniture by stepping towards the middle.
    for (int k = 0; k < 30 && inside_obstacle(room, eye, 0.4); ++k) {
      eye.x() = centre.x() + 0.9 * (eye.x() - centre.x());
      eye.y() = centre.y() + 0.9 * (eye.y() - centre.y());
    }
    eye += Vector3d(shake_x(t), shake_y(t), 0.5 * shake_x(t + 0.37));
    Matrix4d pose = simulation::look_at(eye, target);
    pose.topLeftCorner<3, 3>() = pose.topLeftCorner<3, 3>() * Eigen::AngleAxisd(shake_r(t), Vector3d::UnitZ()).toRotationMatrix();
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace semfuse::host::synth
