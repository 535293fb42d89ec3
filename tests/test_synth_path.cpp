// `semfuse synth`'s camera path (host/synth/camera_path.h) on the default
// scan length: it stays in the room and out of the furniture, walks over
// most of the free floor (not one ring round the middle), pitches down at
// the floor and up over the furniture, comes back to places it has been,
// moves smoothly, and is the same for the same seed. The floor plan it
// walks keeps clear of every footprint and finds ways around them.
#include <gtest/gtest.h>

#include <cmath>

#include "host/synth/camera_path.h"
#include "host/synth/floor_plan.h"
#include "host/synth/room_generator.h"

namespace semfuse::host::synth {
namespace {

using Eigen::Matrix4d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr int kFrames = 1500;  // ScanNet's default scan length at 30 Hz
constexpr double kPi = 3.14159265358979323846;

bool is_shell(const SynthObject& o) { return o.nyu40_id == 1 || o.nyu40_id == 2 || o.nyu40_id == 22; }

double footprint_distance(const SynthObject& o, const Vector2d& p) {
  const double dx = std::max({0.0, o.bounds.min().x() - p.x(), p.x() - o.bounds.max().x()});
  const double dy = std::max({0.0, o.bounds.min().y() - p.y(), p.y() - o.bounds.max().y()});
  return std::hypot(dx, dy);
}

Vector3d eye_of(const Matrix4d& pose) { return pose.topRightCorner<3, 1>(); }
Vector3d axis_of(const Matrix4d& pose) { return pose.block<3, 1>(0, 2); }

class SynthPath : public testing::TestWithParam<uint64_t> {};

TEST_P(SynthPath, WalksTheRoomLikeAScanNetCapture) {
  const uint64_t seed = GetParam();
  const SynthRoom room = generate_room(seed);
  const std::vector<Matrix4d> poses = handheld_path(room, kFrames, seed);
  ASSERT_EQ(poses.size(), static_cast<size_t>(kFrames));

  size_t down_at_floor = 0, up = 0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const Vector3d eye = eye_of(poses[i]), axis = axis_of(poses[i]);
    // In the room, at a hand's height, out of every piece of furniture.
    ASSERT_GT(eye.x(), 0.25) << "frame " << i;
    ASSERT_GT(eye.y(), 0.25) << "frame " << i;
    ASSERT_LT(eye.x(), room.size.x() - 0.25) << "frame " << i;
    ASSERT_LT(eye.y(), room.size.y() - 0.25) << "frame " << i;
    ASSERT_GT(eye.z(), 1.1) << "frame " << i;
    ASSERT_LT(eye.z(), room.size.z() - 0.3) << "frame " << i;
    for (const SynthObject& o : room.objects) {
      if (is_shell(o)) continue;
      ASSERT_GT(footprint_distance(o, eye.head<2>()), 0.25) << "frame " << i << " walks into " << o.raw_category;
    }
    // Pitched well down with the optical axis meeting the floor nearby, or
    // pitched up.
    if (axis.z() < -std::sin(35.0 * kPi / 180.0)) {
      const Vector3d at = eye + (-eye.z() / axis.z()) * axis;
      if ((at - eye).norm() < 3.0 && at.x() > 0 && at.y() > 0 && at.x() < room.size.x() && at.y() < room.size.y()) {
        ++down_at_floor;
      }
    }
    if (axis.z() > std::sin(5.0 * kPi / 180.0)) ++up;
    // Smooth, as a carried camera at 30 Hz: under 3 cm and 3 degrees a frame.
    if (i > 0) {
      EXPECT_LT((eye - eye_of(poses[i - 1])).norm(), 0.03) << "frame " << i;
      EXPECT_GT(axis.dot(axis_of(poses[i - 1])), std::cos(3.0 * kPi / 180.0)) << "frame " << i;
    }
  }
  EXPECT_GT(down_at_floor, poses.size() / 12) << "looks down at the floor too rarely";
  EXPECT_GT(up, poses.size() / 50) << "looks up too rarely";

  // Over most of the free floor: within 0.6 m of more than half its cells.
  const FloorPlan plan(room);
  size_t near = 0;
  const std::vector<Vector2d> cells = plan.free_cells();
  for (const Vector2d& c : cells) {
    for (const Matrix4d& p : poses) {
      if ((eye_of(p).head<2>() - c).norm() < 0.6) {
        ++near;
        break;
      }
    }
  }
  EXPECT_GT(near, cells.size() / 2) << near << " of " << cells.size() << " free cells";

  // Back where it was, 20 s or more later.
  double closest = 1e9;
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = i + 600; j < poses.size(); ++j) closest = std::min(closest, (eye_of(poses[i]) - eye_of(poses[j])).norm());
  }
  EXPECT_LT(closest, 0.1) << "never comes back to a place";

  EXPECT_EQ(handheld_path(room, kFrames, seed), poses);
  EXPECT_NE(handheld_path(room, kFrames, seed + 1), poses);
}

INSTANTIATE_TEST_SUITE_P(Rooms, SynthPath, testing::Values(555u, 3u, 7u));

TEST(SynthFloorPlan, KeepsClearOfFootprintsAndWalksAroundThem) {
  const SynthRoom room = generate_room(555);
  const FloorPlan plan(room, 0.35, 0.1);
  const std::vector<Vector2d> cells = plan.free_cells();
  ASSERT_GT(cells.size(), 500u);
  for (const Vector2d& c : cells) {
    ASSERT_TRUE(plan.is_free(c));
    for (const SynthObject& o : room.objects) {
      if (is_shell(o)) continue;
      ASSERT_GE(footprint_distance(o, c), 0.35 - 1e-9) << o.raw_category;
    }
  }
  // Between the two free cells farthest apart: every step to a neighbour,
  // on free floor, and never shorter than the straight line.
  size_t a = 0, b = 0;
  for (size_t i = 0; i < cells.size(); ++i) {
    if ((cells[i] - cells[0]).norm() > (cells[b] - cells[0]).norm()) b = i;
  }
  for (size_t i = 0; i < cells.size(); ++i) {
    if ((cells[i] - cells[b]).norm() > (cells[a] - cells[b]).norm()) a = i;
  }
  const std::vector<Vector2d> way = plan.walk(cells[a], cells[b]);
  ASSERT_GE(way.size(), 2u);
  EXPECT_EQ(way.front(), cells[a]);
  EXPECT_EQ(way.back(), cells[b]);
  double length = 0.0;
  for (size_t i = 1; i < way.size(); ++i) {
    EXPECT_TRUE(plan.is_free(way[i]));
    EXPECT_LT((way[i] - way[i - 1]).norm(), 0.1 * std::sqrt(2.0) + 1e-9);
    length += (way[i] - way[i - 1]).norm();
  }
  EXPECT_GE(length, (cells[b] - cells[a]).norm() - 1e-9);
  EXPECT_NEAR(plan.walk_lengths(cells[a], {cells[b]}).front(), length, 1e-9);
}

}  // namespace
}  // namespace semfuse::host::synth
