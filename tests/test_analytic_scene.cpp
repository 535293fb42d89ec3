// The analytic scenes and the RGB-D renderer that the fusion tests and the
// benchmark stand on: exact distances, ray hits that agree with them, depth
// that lands on the surface, noise with the promised statistics, usable
// trajectories, determinism and a scan folder that reads back.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <set>

#include "host/simulation/analytic_scene.h"
#include "host/simulation/handheld_trajectory.h"
#include "host/simulation/rgbd_renderer.h"
#include "host/simulation/rgbd_scan_writer.h"

namespace semfuse::simulation {
namespace {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;

const Material kGrey = Material::plain({0.5, 0.5, 0.5});

AnalyticScene one_box(const Vector3d& lo, const Vector3d& hi) {
  AnalyticScene s;
  s.add_box(lo, hi, kGrey, s.add_object("box", 29));
  return s;
}

TEST(AnalyticScene, BoxDistanceIsExact) {
  const AnalyticScene s = one_box({0, 0, 0}, {1, 1, 1});
  EXPECT_NEAR(s.signed_distance({2.0, 0.5, 0.5}), 1.0, 1e-15);               // face
  EXPECT_NEAR(s.signed_distance({2.0, 2.0, 0.5}), std::sqrt(2.0), 1e-15);    // edge
  EXPECT_NEAR(s.signed_distance({2.0, 2.0, 2.0}), std::sqrt(3.0), 1e-15);    // corner
  EXPECT_NEAR(s.signed_distance({0.5, 0.5, 0.9}), -0.1, 1e-15);              // inside
  EXPECT_NEAR(s.signed_distance({0.5, -0.25, 1.5}), std::hypot(0.25, 0.5), 1e-15);
  EXPECT_NEAR(s.distance_to_surface({0.5, 0.5, 0.8}), 0.2, 1e-15);
}

TEST(AnalyticScene, RotatedBoxDistanceIsExact) {
  AnalyticScene s;
  // Long axis along local x, turned 90 degrees: along world y.
  s.add_rotated_box({1, 1, 0}, {1.0, 0.5, 0.5}, std::numbers::pi / 2, kGrey, s.add_object("b", 29));
  EXPECT_NEAR(s.signed_distance({1, 3, 0}), 1.0, 1e-12);
  EXPECT_NEAR(s.signed_distance({3, 1, 0}), 1.5, 1e-12);
  EXPECT_NEAR(s.signed_distance({2.5, 3, 0}), std::hypot(1.0, 1.0), 1e-12);
  // Turned 45 degrees: the corner of a unit square (half 0.5) sits at sqrt(0.5) along x.
  AnalyticScene r;
  r.add_rotated_box({0, 0, 0}, {0.5, 0.5, 0.5}, std::numbers::pi / 4, kGrey, r.add_object("b", 29));
  EXPECT_NEAR(r.signed_distance({2, 0, 0}), 2.0 - std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(r.signed_distance({1, 1, 0}), std::sqrt(2.0) - 0.5, 1e-12);
}

TEST(AnalyticScene, SphereAndCylinderDistanceIsExact) {
  const AnalyticScene s = AnalyticScene::single_sphere({0, 0, 1}, 0.5);
  EXPECT_NEAR(s.signed_distance({0, 0, 2}), 0.5, 1e-15);
  EXPECT_NEAR(s.signed_distance({0, 0, 1}), -0.5, 1e-15);
  EXPECT_NEAR(s.signed_distance({3, 4, 1}), 4.5, 1e-15);

  AnalyticScene c;
  c.add_vertical_cylinder({0, 0, 0}, 1.0, 2.0, kGrey, c.add_object("c", 39));
  EXPECT_NEAR(c.signed_distance({3, 0, 1}), 2.0, 1e-15);                  // side
  EXPECT_NEAR(c.signed_distance({0, 0, 3}), 1.0, 1e-15);                  // top cap
  EXPECT_NEAR(c.signed_distance({0, 0.5, -0.5}), 0.5, 1e-15);             // bottom cap
  EXPECT_NEAR(c.signed_distance({2, 0, 3}), std::sqrt(2.0), 1e-15);       // rim
  EXPECT_NEAR(c.signed_distance({0.5, 0, 1}), -0.5, 1e-15);               // inside, nearer the side
  EXPECT_NEAR(c.signed_distance({0, 0, 1.9}), -0.1, 1e-15);               // inside, nearer the cap
  EXPECT_NEAR(c.signed_distance({0, 3, 4}), std::hypot(2.0, 2.0), 1e-15);
}

TEST(AnalyticScene, RoomShellDistanceIsExactInside) {
  AnalyticScene s;
  s.add_room_shell(Eigen::AlignedBox3d(Vector3d(-2, -2.5, 0), Vector3d(2, 2.5, 2.6)), 0.2, kGrey, kGrey, kGrey);
  EXPECT_NEAR(s.signed_distance({0, 0, 1.0}), 1.0, 1e-15);   // floor
  EXPECT_NEAR(s.signed_distance({0, 0, 2.0}), 0.6, 1e-12);   // ceiling
  EXPECT_NEAR(s.signed_distance({1.7, 0, 1.3}), 0.3, 1e-12); // wall
  EXPECT_NEAR(s.signed_distance({1.9, 2.4, 1.3}), 0.1, 1e-12);
  EXPECT_NEAR(s.signed_distance({0, 0, -0.1}), -0.1, 1e-15); // in the floor slab
  EXPECT_NEAR(s.signed_distance({0, 0, 3.0}), 0.2, 1e-12);   // above the roof
  ASSERT_TRUE(s.room_interior().has_value());
  EXPECT_EQ(s.objects().size(), 3u);
}

TEST(AnalyticScene, BoxRoomObjectsRestOnTheFloorApart) {
  const AnalyticScene s = AnalyticScene::box_room();
  ASSERT_TRUE(s.room_interior());
  std::map<int, Eigen::AlignedBox3d> boxes;
  for (const Solid& solid : s.solids()) boxes[solid.object_id].extend(solid.bounds());
  int furniture = 0;
  for (const auto& [id, box] : boxes) {
    const std::string& name = s.object(id).name;
    if (name == "floor" || name == "wall" || name == "ceiling") continue;
    ++furniture;
    EXPECT_NEAR(box.min().z(), 0.0, 1e-12) << name;
    EXPECT_TRUE(s.room_interior()->contains(box)) << name;
    for (const auto& [other, obox] : boxes) {
      const std::string& oname = s.object(other).name;
      if (other <= id || oname == "floor" || oname == "wall" || oname == "ceiling") continue;
      EXPECT_TRUE(box.intersection(obox).isEmpty()) << name << " overlaps " << oname;
    }
  }
  EXPECT_EQ(furniture, 5);
  const Eigen::AlignedBox3d b = s.bounds();
  EXPECT_NEAR(b.min().x(), -2.2, 1e-12);
  EXPECT_NEAR(b.max().z(), 2.8, 1e-12);
}

TEST(AnalyticScene, IntersectHandValues) {
  const AnalyticScene box = one_box({1, -1, -1}, {2, 1, 1});
  auto h = box.intersect({0, 0, 0}, {3, 0, 0});  // unnormalised direction
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 1.0, 1e-15);
  EXPECT_TRUE(h->normal.isApprox(Vector3d(-1, 0, 0)));
  EXPECT_FALSE(box.intersect({0, 0, 0}, {-1, 0, 0}));
  EXPECT_FALSE(box.intersect({0, 0, 0}, {0, 1, 0}));
  h = box.intersect({1.5, 0, 0}, {0, 0, 1});  // from inside: the exit
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 1.0, 1e-15);
  EXPECT_TRUE(h->normal.isApprox(Vector3d(0, 0, 1)));

  const AnalyticScene ball = AnalyticScene::single_sphere({0, 0, 5}, 1.0);
  h = ball.intersect({0, 0, 0}, {0, 0, 1});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 4.0, 1e-14);
  EXPECT_TRUE(h->normal.isApprox(Vector3d(0, 0, -1)));
  EXPECT_FALSE(ball.intersect({0, 0, 0}, {0, 1.05, 5}));
  ASSERT_TRUE(ball.intersect({0, 0, 0}, {0, 0.99, 5}));

  AnalyticScene cyl;
  cyl.add_vertical_cylinder({0, 0, 0}, 0.5, 1.0, kGrey, cyl.add_object("c", 39));
  h = cyl.intersect({3, 0, 0.5}, {-1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 2.5, 1e-14);
  EXPECT_TRUE(h->normal.isApprox(Vector3d(1, 0, 0)));
  h = cyl.intersect({0.2, 0.1, 3}, {0, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->t, 2.0, 1e-14);
  EXPECT_TRUE(h->normal.isApprox(Vector3d(0, 0, 1)));
  EXPECT_FALSE(cyl.intersect({3, 0, 1.2}, {-1, 0, 0}));  // passes over the top
}

// Sphere tracing with the exact distance: it can never step through a surface.
std::optional<double> march(const AnalyticScene& s, const Vector3d& o, const Vector3d& d) {
  double t = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double dist = s.signed_distance(o + t * d);
    if (dist < 1e-11) return t;
    t += dist;
    if (t > 50.0) return std::nullopt;
  }
  return std::nullopt;
}

TEST(AnalyticScene, IntersectAgreesWithDistanceAndRayMarching) {
  const AnalyticScene s = AnalyticScene::box_room();
  const Eigen::AlignedBox3d room = *s.room_interior();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int rays = 0, marched = 0;
  std::set<int> objects_hit;
  while (rays < 4000) {
    const Vector3d o = room.min() + (room.max() - room.min()).cwiseProduct(Vector3d(u01(rng), u01(rng), u01(rng)));
    if (s.signed_distance(o) < 0.01) continue;
    Vector3d d(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5);
    if (d.norm() < 0.1) continue;
    d.normalize();
    ++rays;
    const auto hit = s.intersect(o, d);
    ASSERT_TRUE(hit) << "a closed room must stop every ray";
    objects_hit.insert(hit->object_id);
    EXPECT_LT(std::abs(s.signed_distance(hit->point)), 1e-9);
    EXPECT_LT((o + hit->t * d - hit->point).norm(), 1e-9);
    EXPECT_NEAR(hit->normal.norm(), 1.0, 1e-12);
    EXPECT_LT(hit->normal.dot(d), 0.0) << "a ray from free space meets a surface from the front";
    EXPECT_GT(s.signed_distance(hit->point + 1e-6 * hit->normal), 0.0);
    EXPECT_LT(s.signed_distance(hit->point - 1e-6 * hit->normal), 0.0);
    if (-hit->normal.dot(d) < 0.05) continue;  // marching crawls along grazing rays
    const auto t = march(s, o, d);
    ASSERT_TRUE(t);
    ++marched;
    EXPECT_NEAR(*t, hit->t, 1e-8);
  }
  EXPECT_GT(marched, 3000);
  EXPECT_EQ(objects_hit.size(), s.objects().size()) << "the random rays should reach every object";
}

TEST(RgbdRenderer, CleanDepthReprojectsOntoTheSurface) {
  const AnalyticScene s = AnalyticScene::box_room();
  const PinholeCamera cam = PinholeCamera::with_fov(160, 120, 60.0);
  const auto poses = handheld_trajectory(s, 8, 3);
  for (const Matrix4d& pose : poses) {
    const RgbdFrame f = render_rgbd(s, cam, pose, DepthNoise{}, 1);
    const Matrix3d R = pose.topLeftCorner<3, 3>();
    const Vector3d eye = pose.topRightCorner<3, 1>();
    int valid = 0;
    double worst = 0.0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const uint16_t d = f.depth_mm[static_cast<size_t>(v) * cam.width + u];
        if (d == 0) continue;
        ++valid;
        const Vector3d ray = cam.ray(u, v);
        const Vector3d p = eye + R * (ray * (d / 1000.0));
        // Rounding to 1 mm in z moves the point up to 0.5 mm * |ray| along the ray.
        const double bound = 0.5e-3 * ray.norm() + 1e-9;
        worst = std::max(worst, s.distance_to_surface(p) / bound);
      }
    EXPECT_EQ(valid, cam.width * cam.height) << "without noise a closed room has depth everywhere";
    EXPECT_LE(worst, 1.0);
  }
}

// A wall at x = distance, facing a camera at the origin that looks along +x.
AnalyticScene wall_at(double distance) {
  AnalyticScene s;
  s.add_box({distance, -20, -20}, {distance + 0.2, 20, 20}, kGrey, s.add_object("wall", 1));
  return s;
}

TEST(RgbdRenderer, NoiseMatchesAxialSigma) {
  const PinholeCamera cam = PinholeCamera::with_fov(200, 150, 60.0);
  DepthNoise noise;
  noise.enabled = true;
  noise.edge_dropout = false;
  noise.grazing_dropout_deg = 89.0;
  noise.max_range_m = 10.0;
  const Matrix4d pose = look_at({0, 0, 0}, {1, 0, 0});
  for (double distance : {0.8, 1.5, 2.5, 4.0}) {
    const AnalyticScene s = wall_at(distance);
    const RgbdFrame f = render_rgbd(s, cam, pose, noise, 11);
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const uint16_t d = f.depth_mm[static_cast<size_t>(v) * cam.width + u];
        ASSERT_NE(d, 0);
        const Vector3d ray = cam.ray(u, v);  // camera z = world x here
        const double z = distance;           // the wall is fronto-parallel
        const double theta = std::acos(1.0 / ray.norm());
        const double sigma = noise.axial_sigma(z, theta);
        // Rounding to whole millimetres adds a uniform error of variance 1/12 mm^2.
        const double r = (d / 1000.0 - z) / std::sqrt(sigma * sigma + 1e-6 / 12.0);
        sum += r, sum2 += r * r, ++n;
      }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    // Within 3% (the brief asks for 10%; 30000 samples estimate it to 0.5%).
    EXPECT_NEAR(sd, 1.0, 0.03) << "at " << distance << " m";
    EXPECT_NEAR(mean, 0.0, 0.03) << "at " << distance << " m";
  }
  EXPECT_NEAR(noise.axial_sigma(0.4), 0.0012, 1e-15);
  EXPECT_NEAR(noise.axial_sigma(2.4), 0.0012 + 0.0019 * 4.0, 1e-15);
  EXPECT_GT(noise.axial_sigma(2.4, 1.2), noise.axial_sigma(2.4, 0.3));
}

TEST(RgbdRenderer, HolesAtGrazingAnglesEdgesAndRandomly) {
  const PinholeCamera cam = PinholeCamera::with_fov(160, 120, 60.0);
  const Matrix4d pose = look_at({0, 0, 0}, {1, 0, 0});
  DepthNoise noise;
  noise.enabled = true;
  noise.max_range_m = 100.0;

  // A floor seen from 0.3 m above: far pixels meet it beyond 80 degrees.
  AnalyticScene floor;
  floor.add_box({-50, -50, -1.3}, {50, 50, -0.3}, kGrey, floor.add_object("floor", 2));
  const RgbdFrame f = render_rgbd(floor, cam, look_at({0, 0, 0}, {1, 0, -0.2}), noise, 5);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const size_t i = static_cast<size_t>(v) * cam.width + u;
      if (f.object_ids[i] == 0) continue;
      const Matrix3d R = look_at({0, 0, 0}, {1, 0, -0.2}).topLeftCorner<3, 3>();
      const Vector3d d = (R * cam.ray(u, v)).normalized();
      const double angle = std::acos(-d.z()) * 180.0 / std::numbers::pi;
      if (angle > 80.5) {
        EXPECT_EQ(f.depth_mm[i], 0) << "grazing at " << angle;
      }
      // Not grazing: measured (there is no depth edge on a plain floor).
      if (angle < 79.5) {
        EXPECT_NE(f.depth_mm[i], 0) << "angle " << angle;
      }
    }

  // A ball 1 m in front of a wall: its silhouette becomes a hole, inside and out.
  AnalyticScene edge = wall_at(3.0);
  edge.add_sphere({2.0, 0, 0}, 0.3, kGrey, edge.add_object("ball", 40));
  DepthNoise no_grazing = noise;
  no_grazing.grazing_dropout_deg = 90.0;
  const RgbdFrame e = render_rgbd(edge, cam, pose, no_grazing, 5);
  const RgbdFrame clean = render_rgbd(edge, cam, pose, DepthNoise{}, 5);
  int boundary = 0, holes_at_boundary = 0, other_holes = 0;
  for (int v = 1; v + 1 < cam.height; ++v)
    for (int u = 1; u + 1 < cam.width; ++u) {
      const size_t i = static_cast<size_t>(v) * cam.width + u;
      const int id = clean.object_ids[i];
      const bool at_edge = clean.object_ids[i - 1] != id || clean.object_ids[i + 1] != id ||
                           clean.object_ids[i - cam.width] != id || clean.object_ids[i + cam.width] != id;
      if (at_edge) {
        ++boundary;
        holes_at_boundary += e.depth_mm[i] == 0;
      } else {
        other_holes += e.depth_mm[i] == 0;
      }
    }
  EXPECT_GT(boundary, 50);
  EXPECT_EQ(holes_at_boundary, boundary);
  EXPECT_EQ(other_holes, 0);

  // Random dropout at 10%.
  DepthNoise random = noise;
  random.edge_dropout = false;
  random.dropout_rate = 0.1;
  const RgbdFrame r = render_rgbd(wall_at(2.0), cam, pose, random, 9);
  int zeros = 0;
  for (uint16_t d : r.depth_mm) zeros += d == 0;
  EXPECT_NEAR(zeros / double(r.depth_mm.size()), 0.1, 0.01);

  // The working range.
  DepthNoise range = noise;
  range.max_range_m = 1.0;
  const RgbdFrame far = render_rgbd(wall_at(2.0), cam, pose, range, 9);
  for (uint16_t d : far.depth_mm) ASSERT_EQ(d, 0);
}

TEST(RgbdRenderer, ColourIsTexturedAndShaded) {
  const AnalyticScene s = AnalyticScene::box_room();
  const PinholeCamera cam = PinholeCamera::with_fov(160, 120, 60.0);
  const Matrix4d pose = handheld_trajectory(s, 4, 1)[0];
  const RgbdFrame f = render_rgbd(s, cam, pose, DepthNoise{}, 1);
  std::set<uint32_t> colours;
  for (size_t i = 0; i < f.object_ids.size(); ++i)
    colours.insert(f.rgb[3 * i] << 16 | f.rgb[3 * i + 1] << 8 | f.rgb[3 * i + 2]);
  EXPECT_GE(colours.size(), 12u);
  // The colour of a pixel is the shaded albedo at its hit.
  const Vector3d eye = pose.topRightCorner<3, 1>();
  const Matrix3d R = pose.topLeftCorner<3, 3>();
  const int u = 80, v = 60;
  const auto hit = s.intersect(eye, R * cam.ray(u, v));
  ASSERT_TRUE(hit);
  const Vector3d c = shade(hit->albedo, hit->normal) * 255.0;
  const size_t i = static_cast<size_t>(v) * cam.width + u;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.rgb[3 * i + k], c[k], 0.5);
  EXPECT_EQ(f.object_ids[i], hit->object_id);
}

void expect_valid_poses(const AnalyticScene& s, const std::vector<Matrix4d>& poses, bool in_room,
                        size_t render_every) {
  const PinholeCamera cam = PinholeCamera::with_fov(128, 96, 60.0);
  const DepthNoise noise = DepthNoise::kinect_like();
  for (size_t k = 0; k < poses.size(); ++k) {
    const Matrix4d& T = poses[k];
    const Matrix3d R = T.topLeftCorner<3, 3>();
    EXPECT_LT((R.transpose() * R - Matrix3d::Identity()).norm(), 1e-12) << "frame " << k;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12) << "frame " << k;
    EXPECT_TRUE(T.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) << "frame " << k;
    const Vector3d eye = T.topRightCorner<3, 1>();
    EXPECT_GT(s.signed_distance(eye), 0.3) << "frame " << k;
    if (in_room) {
      EXPECT_GE(eye.z(), 1.29) << "frame " << k;
      EXPECT_LE(eye.z(), 1.71) << "frame " << k;
    }
    if (k > 0) {  // smooth: 30 Hz steps of a handheld camera
      const Matrix4d& P = poses[k - 1];
      EXPECT_LT((eye - P.topRightCorner<3, 1>()).norm(), 0.08) << "frame " << k;
      const double angle = Eigen::AngleAxisd(P.topLeftCorner<3, 3>().transpose() * R).angle();
      EXPECT_LT(angle, 4.0 * std::numbers::pi / 180.0) << "frame " << k;
    }
    if (k % render_every != 0) continue;
    const RgbdFrame f = render_rgbd(s, cam, T, noise, frame_seed(1, k));
    int near_enough = 0;
    for (uint16_t d : f.depth_mm) near_enough += d >= 500 && d <= 4000;
    EXPECT_GT(near_enough, 0.5 * f.depth_mm.size()) << "frame " << k;
  }
}

TEST(Trajectory, HandheldWalkInTheRoomIsUsable) {
  const AnalyticScene s = AnalyticScene::box_room();
  // 300 frames: one loop of the room in 10 s at 30 Hz.
  const auto poses = handheld_trajectory(s, 300, 1);
  ASSERT_EQ(poses.size(), 300u);
  expect_valid_poses(s, poses, true, 2);
  // Different seeds, different walks.
  EXPECT_FALSE(handheld_trajectory(s, 300, 2)[10].isApprox(poses[10]));
}

TEST(Trajectory, OrbitAroundASceneWithoutARoom) {
  const AnalyticScene s = AnalyticScene::single_sphere({0, 0, 1}, 0.5);
  const auto poses = handheld_trajectory(s, 60, 4);
  const PinholeCamera cam = PinholeCamera::with_fov(64, 48, 60.0);
  for (const Matrix4d& T : poses) {
    EXPECT_GT(s.signed_distance(T.topRightCorner<3, 1>()), 0.5);
    // The sphere is in the middle of the picture.
    const RgbdFrame f = render_rgbd(s, cam, T, DepthNoise{}, 0);
    EXPECT_NE(f.depth_mm[24 * 64 + 32], 0);
  }
}

TEST(RgbdRenderer, DeterministicForASeedWhateverTheThreads) {
  const AnalyticScene s = AnalyticScene::box_room();
  const PinholeCamera cam = PinholeCamera::with_fov(96, 72, 60.0);
  const Matrix4d pose = handheld_trajectory(s, 10, 5)[3];
  const DepthNoise noise = DepthNoise::kinect_like();
  const RgbdFrame a = render_rgbd(s, cam, pose, noise, 42, 1);
  const RgbdFrame b = render_rgbd(s, cam, pose, noise, 42, 3);
  const RgbdFrame c = render_rgbd(s, cam, pose, noise, 43, 2);
  EXPECT_EQ(a.depth_mm, b.depth_mm);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.object_ids, b.object_ids);
  EXPECT_NE(a.depth_mm, c.depth_mm);
  EXPECT_EQ(a.rgb, c.rgb) << "colour has no noise";
  const auto p1 = handheld_trajectory(s, 20, 9), p2 = handheld_trajectory(s, 20, 9);
  for (size_t i = 0; i < p1.size(); ++i) EXPECT_EQ(p1[i], p2[i]);
  EXPECT_NE(frame_seed(1, 0), frame_seed(1, 1));
  EXPECT_NE(frame_seed(1, 0), frame_seed(2, 0));
}

std::vector<std::string> lines_of(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

TEST(ScanFolder, WritesWhatOpenCvReadsBack) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("semfuse-analytic-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  const AnalyticScene s = AnalyticScene::box_room();
  const PinholeCamera cam = PinholeCamera::with_fov(80, 60, 58.0);
  const auto poses = handheld_trajectory(s, 3, 2);
  std::vector<RgbdFrame> frames;
  for (size_t i = 0; i < poses.size(); ++i)
    frames.push_back(render_rgbd(s, cam, poses[i], DepthNoise::kinect_like(), frame_seed(2, i)));
  write_frame_folder(dir, cam, frames);

  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_NE(e.path().extension(), ".partial") << e.path();
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 10);

  // K: three rows, full precision.
  const auto k = lines_of(dir / "intrinsics.K.txt");
  ASSERT_EQ(k.size(), 3u);
  double fx, zero, cx, fy, cy;
  ASSERT_EQ(std::sscanf(k[0].c_str(), "%lf %lf %lf", &fx, &zero, &cx), 3);
  ASSERT_EQ(std::sscanf(k[1].c_str(), "%lf %lf %lf", &zero, &fy, &cy), 3);
  EXPECT_EQ(fx, cam.fx);
  EXPECT_EQ(fy, cam.fy);
  EXPECT_EQ(cx, cam.cx);
  EXPECT_EQ(cy, cam.cy);
  EXPECT_EQ(k[2], "0 0 1");

  for (size_t i = 0; i < frames.size(); ++i) {
    const int idx = static_cast<int>(i);
    const cv::Mat depth = cv::imread(frame_path(dir, idx, "depth.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(depth.type(), CV_16UC1);
    ASSERT_EQ(depth.cols, cam.width);
    ASSERT_EQ(depth.rows, cam.height);
    const cv::Mat bgr = cv::imread(frame_path(dir, idx, "color.png").string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(bgr.type(), CV_8UC3);
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const size_t p = static_cast<size_t>(v) * cam.width + u;
        ASSERT_EQ(depth.at<uint16_t>(v, u), frames[i].depth_mm[p]);
        const cv::Vec3b c = bgr.at<cv::Vec3b>(v, u);
        ASSERT_EQ(c[2], frames[i].rgb[3 * p + 0]);
        ASSERT_EQ(c[1], frames[i].rgb[3 * p + 1]);
        ASSERT_EQ(c[0], frames[i].rgb[3 * p + 2]);
      }
    const auto pose_lines = lines_of(frame_path(dir, idx, "pose.txt"));
    ASSERT_EQ(pose_lines.size(), 4u);
    for (int r = 0; r < 4; ++r) {
      double m[4];
      ASSERT_EQ(std::sscanf(pose_lines[r].c_str(), "%lf %lf %lf %lf", &m[0], &m[1], &m[2], &m[3]), 4);
      for (int c = 0; c < 4; ++c) EXPECT_EQ(m[c], frames[i].camera_to_world(r, c)) << "frame " << i;
    }
    EXPECT_EQ(pose_lines[3], "0 0 0 1");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace semfuse::simulation
