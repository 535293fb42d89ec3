#include "host/synth/camera_path.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "host/simulation/camera.h"
#include "host/synth/floor_plan.h"
#include "host/synth/random.h"

namespace semfuse::host::synth {

using Eigen::Matrix4d;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFps = 30.0;
constexpr uint16_t kFloor = 2;
constexpr uint16_t kCeiling = 22;  // nyu40: never a gaze point (people rarely scan the ceiling)

constexpr double degrees(double d) { return d * kPi / 180.0; }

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

// A closed loop over the free floor through stations spread over all of it
// (farthest-point sampling, at most `spacing` apart), visited nearest first
// and tidied by 2-opt, each leg the floor plan's shortest walk, the corners
// smoothed. Stations are spread wider until the loop is no longer than
// `max_length` (or 3 m apart).
class FloorLoop {
 public:
  FloorLoop(const FloorPlan& plan, double max_length, Random& rng) {
    const std::vector<Vector2d> cells = plan.free_cells();
    const Vector2d start = cells[static_cast<size_t>(rng.integer(0, static_cast<int>(cells.size()) - 1))];
    for (double spacing = 1.5;; spacing *= 1.2) {
      build(plan, cells, start, spacing);
      if (length() <= max_length || spacing > 3.0) break;
    }
  }

  double length() const { return arc_.back(); }

  Vector2d at(double s) const {
    if (length() < 1e-9) return points_.front();
    s = std::fmod(s, length());
    if (s < 0.0) s += length();
    const size_t i = static_cast<size_t>(std::upper_bound(arc_.begin(), arc_.end(), s) - arc_.begin());
    const size_t hi = std::min(i, arc_.size() - 1), lo = hi - 1;
    const double span = arc_[hi] - arc_[lo];
    const double f = span > 0.0 ? (s - arc_[lo]) / span : 0.0;
    return points_[lo] + f * (points_[hi] - points_[lo]);
  }

 private:
  void build(const FloorPlan& plan, const std::vector<Vector2d>& cells, const Vector2d& start, double spacing) {
    std::vector<Vector2d> stations{start};
    std::vector<double> nearest(cells.size());
    for (size_t i = 0; i < cells.size(); ++i) nearest[i] = (cells[i] - start).norm();
    while (stations.size() < 40) {
      const size_t far = static_cast<size_t>(std::max_element(nearest.begin(), nearest.end()) - nearest.begin());
      if (nearest[far] < spacing) break;
      stations.push_back(cells[far]);
      for (size_t i = 0; i < cells.size(); ++i) nearest[i] = std::min(nearest[i], (cells[i] - cells[far]).norm());
    }
    const std::vector<size_t> order = tour(plan, stations);

    std::vector<Vector2d> way;
    for (size_t k = 0; k < order.size(); ++k) {
      const std::vector<Vector2d> leg = plan.walk(stations[order[k]], stations[order[(k + 1) % order.size()]]);
      way.insert(way.end(), leg.begin() + (way.empty() ? 0 : 1), leg.end());
    }
    // Even steps, then a circular moving average (kept only where it stays
    // on free floor) to round the grid's corners.
    constexpr double kStep = 0.025, kWindow = 0.4;
    std::vector<Vector2d> even{way.front()};
    for (size_t i = 1; i < way.size(); ++i) {
      const Vector2d a = way[i - 1], b = way[i];
      const int n = std::max(1, static_cast<int>(std::round((b - a).norm() / kStep)));
      for (int j = 1; j <= n; ++j) even.push_back(a + (b - a) * (static_cast<double>(j) / n));
    }
    if (even.size() > 1) even.pop_back();  // the loop's end is its start
    const int half = static_cast<int>(kWindow / kStep);
    const int n = static_cast<int>(even.size());
    points_.clear();
    for (int i = 0; i < n; ++i) {
      Vector2d sum = Vector2d::Zero();
      for (int j = -half; j <= half; ++j) sum += even[((i + j) % n + n) % n];
      const Vector2d smooth = sum / (2 * half + 1);
      points_.push_back(plan.is_free(smooth) ? smooth : even[i]);
    }
    points_.push_back(points_.front());
    arc_.assign(1, 0.0);
    for (size_t i = 1; i < points_.size(); ++i) arc_.push_back(arc_.back() + (points_[i] - points_[i - 1]).norm());
  }

  // Station order from station 0, by walking distance.
  static std::vector<size_t> tour(const FloorPlan& plan, const std::vector<Vector2d>& stations) {
    const size_t n = stations.size();
    std::vector<std::vector<double>> d(n);
    for (size_t i = 0; i < n; ++i) d[i] = plan.walk_lengths(stations[i], stations);
    std::vector<size_t> order{0};
    std::vector<bool> used(n, false);
    used[0] = true;
    while (order.size() < n) {
      size_t best = n;
      for (size_t j = 0; j < n; ++j) {
        if (!used[j] && (best == n || d[order.back()][j] < d[order.back()][best])) best = j;
      }
      used[best] = true;
      order.push_back(best);
    }
    // 2-opt: reverse a stretch wherever that shortens the loop.
    for (int pass = 0; pass < 50; ++pass) {
      bool better = false;
      for (size_t i = 1; i + 1 < n; ++i) {
        for (size_t j = i + 1; j < n; ++j) {
          const size_t a = order[i - 1], b = order[i], c = order[j], e = order[(j + 1) % n];
          if (d[a][c] + d[b][e] < d[a][b] + d[c][e] - 1e-9) {
            std::reverse(order.begin() + static_cast<long>(i), order.begin() + static_cast<long>(j) + 1);
            better = true;
          }
        }
      }
      if (!better) break;
    }
    return order;
  }

  std::vector<Vector2d> points_;
  std::vector<double> arc_;
};

// A piece of the room's surface to look at: the area-weighted middle of the
// triangles in one 40 cm cell facing one way, how often the camera has
// looked at it so far.
struct GazePoint {
  Vector3d position, normal;
  uint16_t instance = 0;
  bool floor = false;
  int looks = 0;
};

std::vector<GazePoint> gaze_points(const SynthRoom& room) {
  const LabelledMesh& m = room.mesh;
  struct Sum {
    Vector3d position = Vector3d::Zero(), normal = Vector3d::Zero();
    double area = 0.0;
    uint16_t instance = 0;
    bool floor = false;
  };
  std::map<std::array<int, 4>, Sum> cells;  // ordered: the same points in the same order every time
  constexpr double kCell = 0.4;
  const auto vertex = [&](uint32_t v) {
    return Vector3d(m.mesh.positions[3 * v], m.mesh.positions[3 * v + 1], m.mesh.positions[3 * v + 2]);
  };
  for (size_t t = 0; t < m.mesh.triangle_count(); ++t) {
    const uint32_t* tri = &m.mesh.indices[3 * t];
    if (m.labels[tri[0]] == kCeiling) continue;
    const Vector3d a = vertex(tri[0]), b = vertex(tri[1]), c = vertex(tri[2]);
    const Vector3d cross = (b - a).cross(c - a);
    const double area = 0.5 * cross.norm();
    if (area <= 0.0) continue;
    // The builder's normals point into free space; the winding may not.
    Vector3d n = cross.normalized();
    const Vector3d stored(m.mesh.normals[3 * tri[0]], m.mesh.normals[3 * tri[0] + 1], m.mesh.normals[3 * tri[0] + 2]);
    if (n.dot(stored) < 0.0) n = -n;
    int axis = 0;
    n.cwiseAbs().maxCoeff(&axis);
    const Vector3d centre = (a + b + c) / 3.0;
    const std::array<int, 4> key{static_cast<int>(std::floor(centre.x() / kCell)),
                                 static_cast<int>(std::floor(centre.y() / kCell)),
                                 static_cast<int>(std::floor(centre.z() / kCell)), 2 * axis + (n[axis] > 0.0)};
    Sum& s = cells[key];
    if (s.area == 0.0) {
      s.instance = m.instances[tri[0]];
      s.floor = m.labels[tri[0]] == kFloor;
    }
    s.position += area * centre;
    s.normal += area * n;
    s.area += area;
  }
  std::vector<GazePoint> points;
  for (const auto& [key, s] : cells) {
    if (s.area < 0.002 || s.normal.norm() < 1e-9) continue;  // slivers
    points.push_back({s.position / s.area, s.normal.normalized(), s.instance, s.floor, 0});
  }
  return points;
}

// Whether the segment from a to b passes through the box (slab test over
// the segment's middle, so boxes at either end do not count).
bool segment_hits_box(const Vector3d& a, const Vector3d& b, const Eigen::AlignedBox3f& box) {
  double lo = 0.02, hi = 0.98;
  for (int k = 0; k < 3; ++k) {
    const double d = b[k] - a[k];
    const double bmin = box.min()[k], bmax = box.max()[k];
    if (std::abs(d) < 1e-12) {
      if (a[k] < bmin || a[k] > bmax) return false;
      continue;
    }
    double t0 = (bmin - a[k]) / d, t1 = (bmax - a[k]) / d;
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  return true;
}

double pitch_of(const Vector3d& d) { return std::asin(std::clamp(d.z() / d.norm(), -1.0, 1.0)); }
double angle_between(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

// How the camera is held for one look: around level at walls and
// furniture, down at the floor in front, or up at the walls and furniture
// tops above eye height.
struct Hold {
  double lo, hi;  // pitch range, radians, up positive
  bool floor;     // at floor points, else at any other
};
constexpr Hold kLevel{degrees(-45.0), degrees(20.0), false}, kDown{degrees(-70.0), degrees(-38.0), true},
    kUp{degrees(3.0), degrees(35.0), false};

// Picks where the camera at `eye` looks next: a gaze point within reach,
// facing the camera, not behind furniture, as `hold` says, looked at least
// so far, turning little from `current` (any way when `current` is zero);
// then counts a look for every point in that view.
Vector3d next_gaze(std::vector<GazePoint>& points, const std::vector<SynthObject>& objects, const Vector3d& eye,
                   const Vector3d& current, const Hold& hold, Random& rng) {
  constexpr double kNear = 0.5, kFar = 3.2, kMaxTurn = degrees(75.0);
  const auto reachable = [&](const GazePoint& g) {
    const Vector3d to = g.position - eye;
    const double d = to.norm();
    if (d < kNear || d > kFar) return false;
    if (g.normal.dot(-to) < 0.3 * d) return false;  // seen edge-on or from behind
    return true;
  };
  const auto visible = [&](const GazePoint& g) {
    if (!reachable(g)) return false;
    for (const SynthObject& o : objects) {
      if (o.object_id + 1 == g.instance || o.nyu40_id == 1 || o.nyu40_id == 2 || o.nyu40_id == kCeiling) continue;
      if (segment_hits_box(eye, g.position, o.bounds)) return false;
    }
    return true;
  };
  // What the camera could see from here, and for each point how many of
  // those never looked at would share its view: turning to where most of
  // the room is still unseen is how a person covers it.
  constexpr double kView = degrees(20.0);  // what a depth camera (about 58 x 45 degrees) sees well
  std::vector<size_t> in_sight;
  for (size_t i = 0; i < points.size(); ++i) {
    if (visible(points[i])) in_sight.push_back(i);
  }
  std::vector<double> unseen_around(points.size(), 0.0);
  double most_unseen = 0.0;
  for (size_t i : in_sight) {
    const Vector3d to = (points[i].position - eye).normalized();
    for (size_t j : in_sight) {
      if (points[j].looks == 0 && to.dot((points[j].position - eye).normalized()) > std::cos(kView)) {
        unseen_around[i] += 1.0;
      }
    }
    most_unseen = std::max(most_unseen, unseen_around[i]);
  }
  const bool turning = current.norm() > 0.0;
  size_t best = points.size();
  double best_score = 0.0;
  // Within the turn and hold asked; failing that, any turn; failing that,
  // held level.
  for (int relax = 0; relax < 3 && best == points.size(); ++relax) {
    const Hold& h = relax < 2 ? hold : kLevel;
    for (size_t i = 0; i < points.size(); ++i) {
      const Vector3d to = points[i].position - eye;
      const double turn = turning ? angle_between(current, to) : 0.0;
      if (relax == 0 && turn > kMaxTurn) continue;
      const double pitch = pitch_of(to);
      if (points[i].floor != h.floor || pitch < h.lo || pitch > h.hi || !visible(points[i])) continue;
      // Least looked at, most unseen around it; then a couple of metres
      // away, near where the camera points.
      const double unseen = most_unseen > 0.0 ? unseen_around[i] / most_unseen : 0.0;
      const double score = points[i].looks - unseen + 0.5 * turn / kMaxTurn + 0.15 * std::abs(to.norm() - 1.8) +
                           0.3 * rng.uniform();
      if (best == points.size() || score < best_score) {
        best = i;
        best_score = score;
      }
    }
  }
  Vector3d dir;
  if (best == points.size()) {
    // Nothing in reach (a very cramped spot): turn 60 degrees to the left.
    const Vector3d base = turning ? current : Vector3d(1.0, 0.0, 0.0);
    dir = Eigen::AngleAxisd(degrees(60.0), Vector3d::UnitZ()) * Vector3d(base.x(), base.y(), 0.0).normalized();
    dir.z() = -0.3;
  } else {
    dir = points[best].position - eye;
  }
  dir.normalize();
  for (size_t i : in_sight) {
    if (angle_between(dir, points[i].position - eye) < kView) ++points[i].looks;
  }
  return dir;
}

struct GazeKey {
  double time;     // seconds: the camera looks along `direction` from here ...
  double settled;  // ... until here, then turns towards the next key's
  Vector3d direction;
};

}  // namespace

std::vector<Matrix4d> handheld_path(const SynthRoom& room, int frames, uint64_t seed) {
  std::vector<Matrix4d> poses;
  if (frames <= 0) return poses;
  Random rng(seed);
  Random walk_rng = rng.fork(1), gaze_rng = rng.fork(2);
  const double seconds = frames / kFps;

  // Walking pace: the loop once and a little more in the scan's length
  // (coming back to where it began), at a stroll of at most 0.5 m/s;
  // stop-and-go on top.
  constexpr double kMaxSpeed = 0.5;
  const FloorPlan plan(room);
  const FloorLoop loop(plan, 0.85 * seconds * kMaxSpeed, walk_rng);
  const double speed = std::clamp(loop.length() / (0.85 * seconds), 0.15, kMaxSpeed);
  const double start = walk_rng.uniform(0.0, std::max(loop.length(), 1e-9));
  const double surge_freq = 0.125;  // Hz
  const double surge = 0.4 * speed / (2.0 * kPi * surge_freq);
  const double surge_phase = walk_rng.uniform(0.0, 2.0 * kPi);
  const auto walked = [&](double t) {
    return start + speed * t + surge * (std::sin(2.0 * kPi * surge_freq * t + surge_phase) - std::sin(surge_phase));
  };
  const Wobble height(walk_rng, 0.08, 0.05 * seconds);
  const auto eye_at = [&](double t) {
    const Vector2d p = loop.at(walked(t));
    return Vector3d(p.x(), p.y(), std::min(1.38 + height(t / seconds), room.size.z() - 0.4));
  };

  // Gaze keys: look, dwell, turn to the next point, at about 50 degrees a
  // second (ScanNet's operators sweep slowly).
  std::vector<GazePoint> points = gaze_points(room);
  std::vector<GazeKey> keys;
  // One look in five down at the floor, one in eight up over the furniture.
  const auto hold = [&]() {
    const double r = gaze_rng.uniform();
    return r < 0.2 ? kDown : r < 0.33 ? kUp : kLevel;
  };
  Vector3d dir = next_gaze(points, room.objects, eye_at(0.0), Vector3d::Zero(), kLevel, gaze_rng);
  double t = 0.0;
  while (true) {
    const double settled = t + gaze_rng.uniform(0.4, 1.0);
    keys.push_back({t, settled, dir});
    if (settled >= seconds) break;
    const Vector3d next = next_gaze(points, room.objects, eye_at(settled + 1.0), dir, hold(), gaze_rng);
    t = settled + std::max(0.6, angle_between(dir, next) / degrees(50.0));
    dir = next;
  }
  const auto gaze_at = [&](double time) {
    size_t k = 0;
    while (k + 1 < keys.size() && keys[k + 1].time <= time) ++k;
    if (k + 1 == keys.size() || time <= keys[k].settled) return keys[k].direction;
    const double f = (time - keys[k].settled) / (keys[k + 1].time - keys[k].settled);
    const double s = f * f * (3.0 - 2.0 * f);  // smoothstep: start and stop gently
    const Eigen::Quaterniond full = Eigen::Quaterniond::FromTwoVectors(keys[k].direction, keys[k + 1].direction);
    return (Eigen::Quaterniond::Identity().slerp(s, full) * keys[k].direction).normalized().eval();
  };

  // Hand shake at 1-3 Hz for a 30 Hz camera: a few millimetres and a fraction
  // of a degree.
  Random shake_rng = rng.fork(3);
  const Wobble shake_x(shake_rng, 0.004, 1.2 * seconds), shake_y(shake_rng, 0.004, 1.1 * seconds),
      shake_r(shake_rng, 0.004, 1.3 * seconds);

  poses.reserve(static_cast<size_t>(frames));
  for (int i = 0; i < frames; ++i) {
    const double time = i / kFps;
    const double u = static_cast<double>(i) / frames;  // 0 .. 1 over the scan, for the shake
    const Vector3d eye = eye_at(time) + Vector3d(shake_x(u), shake_y(u), 0.5 * shake_x(u + 0.37));
    Matrix4d pose = simulation::look_at(eye, eye + gaze_at(time));
    pose.topLeftCorner<3, 3>() =
        pose.topLeftCorner<3, 3>() * Eigen::AngleAxisd(shake_r(u), Vector3d::UnitZ()).toRotationMatrix();
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace semfuse::host::synth
