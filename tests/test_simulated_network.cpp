// The simulated network (`--semantics simulated`): its output depends on
// the seed, the frame's content and pose, never on the frame number, the
// order of frames or the thread; an object's verdict holds across views
// from similar directions and may change from far-off ones; its mistakes
// follow rdfnet_lite's confusions; and `simulated-independent` is the
// earlier simulated segmenter, unchanged.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <numbers>
#include <thread>

#include "host/scan/scan_source.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/segmenters/simulated_network.h"
#include "host/segmenters/simulated_segmenter.h"

namespace semfuse::test {
namespace {

using host::ClassConfidences;
using host::ClassSet;
using host::Frame;

host::ScanNetLabelMap label_map() {
  std::vector<host::LabelMapEntry> entries;
  auto add = [&](uint32_t id, const char* name, uint16_t nyu40) {
    host::LabelMapEntry e;
    e.id = id;
    e.raw_category = e.category = name;
    e.nyu40id = nyu40;
    entries.push_back(e);
  };
  add(1, "wall", 1);
  add(2, "desk", 14);
  add(3, "chair", 5);
  return host::ScanNetLabelMap(entries);
}

constexpr uint32_t kWidth = 160, kHeight = 120;

// A wall 3 m ahead (instance 1) with an object of label `object_label`
// (instance 2) 1.8 m ahead in the middle, on a floor-less plane; labels at
// twice the depth image's resolution, as ScanNet's colour-sized ones are.
// The camera looks along the world's +y from (0, -1.8, 1.2), turned by
// `turn_degrees` about the vertical through the object.
Frame object_before_wall(uint16_t object_label, double turn_degrees, uint32_t index = 0) {
  Frame f;
  f.index = index;
  f.width = kWidth;
  f.height = kHeight;
  f.intrinsics = {150.0f, 150.0f, 79.5f, 59.5f};
  f.depth.assign(kWidth * kHeight, 3000);
  for (uint32_t v = 40; v < 80; ++v)
    for (uint32_t u = 55; u < 105; ++u) f.depth[v * kWidth + u] = 1800;
  f.label_width = 2 * kWidth;
  f.label_height = 2 * kHeight;
  f.labels.assign(f.label_width * f.label_height, 1);
  f.instances.assign(f.label_width * f.label_height, 1);
  for (uint32_t v = 80; v < 160; ++v)
    for (uint32_t u = 110; u < 210; ++u) {
      f.labels[v * f.label_width + u] = object_label;
      f.instances[v * f.label_width + u] = 2;
    }
  // Camera axes in the world: x right, y down, z forward = world +y.
  Eigen::Matrix4d base = Eigen::Matrix4d::Identity();
  base.topLeftCorner<3, 3>() << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  base.topRightCorner<3, 1>() = Eigen::Vector3d(0, -1.8, 1.2);
  const Eigen::Vector3d centre(0, 0, 1.2);
  Eigen::Affine3d turn = Eigen::Translation3d(centre) *
                         Eigen::AngleAxisd(turn_degrees * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()) *
                         Eigen::Translation3d(-centre);
  f.camera_to_world = turn.matrix() * base;
  return f;
}

// The class most of the object's depth pixels (x 55..104, y 40..79, inset
// past the bleeding) are given.
uint32_t object_verdict(const ClassConfidences& c) {
  std::map<uint32_t, int> votes;
  for (uint32_t v = 46; v < 74; ++v)
    for (uint32_t u = 61; u < 99; ++u) ++votes[host::argmax_class(c, v * c.width + u).value_or(99)];
  return std::max_element(votes.begin(), votes.end(), [](auto& a, auto& b) { return a.second < b.second; })->first;
}

host::SimulatedNetworkOptions seeded(uint64_t seed) {
  host::SimulatedNetworkOptions o;
  o.seed = seed;
  return o;
}

TEST(SimulatedNetwork, SameSeedSameOutputWhateverTheFrameNumberOrderOrThread) {
  const ClassSet classes = ClassSet::scannet20();
  host::SimulatedNetworkSegmenter a(label_map(), classes, seeded(3)), b(label_map(), classes, seeded(3));
  host::SimulatedNetworkSegmenter other(label_map(), classes, seeded(4));
  const std::vector<double> turns = {0.0, 40.0, 130.0, 250.0};
  std::vector<ClassConfidences> first;
  for (double turn : turns) first.push_back(a.segment(object_before_wall(3, turn), 0));
  ASSERT_EQ(first[0].width, kWidth);  // at the depth image's resolution
  ASSERT_EQ(first[0].height, kHeight);
  // b sees the views in reverse order and under other frame numbers.
  for (size_t i = turns.size(); i-- > 0;) {
    EXPECT_EQ(b.segment(object_before_wall(3, turns[i], 1000 + static_cast<uint32_t>(i)), i).values, first[i].values) << i;
  }
  // Two segmenters on two threads at once.
  std::vector<ClassConfidences> threaded(turns.size());
  host::SimulatedNetworkSegmenter c(label_map(), classes, seeded(3)), d(label_map(), classes, seeded(3));
  std::thread t1([&] { for (size_t i = 0; i < turns.size(); i += 2) threaded[i] = c.segment(object_before_wall(3, turns[i]), i); });
  std::thread t2([&] { for (size_t i = 1; i < turns.size(); i += 2) threaded[i] = d.segment(object_before_wall(3, turns[i]), i); });
  t1.join();
  t2.join();
  for (size_t i = 0; i < turns.size(); ++i) EXPECT_EQ(threaded[i].values, first[i].values) << i;
  // Another seed errs elsewhere.
  EXPECT_NE(other.segment(object_before_wall(3, 0.0), 0).values, first[0].values);
}

// With no systematic share, a chair's verdict is drawn per viewing bin:
// from one degree away it is the same but for the few objects whose bin
// edge lies in between; from the far side it is drawn anew.
TEST(SimulatedNetwork, VerdictsHoldFromSimilarDirectionsAndMayChangeFromOthers) {
  const ClassSet classes = ClassSet::scannet20();
  int near_changes = 0, far_changes = 0, wrong = 0;
  constexpr int kSeeds = 60;
  for (uint64_t seed = 0; seed < kSeeds; ++seed) {
    host::SimulatedNetworkOptions o = seeded(seed);
    o.systematic_share = 0;
    o.near_error = o.mid_error = o.far_error = 0;
    host::SimulatedNetworkSegmenter sim(label_map(), classes, o);
    const uint32_t here = object_verdict(sim.segment(object_before_wall(3, 20.0), 0));
    near_changes += here != object_verdict(sim.segment(object_before_wall(3, 21.0), 1));
    far_changes += here != object_verdict(sim.segment(object_before_wall(3, 200.0), 2));
    wrong += here != 4;  // the chair's position in scannet20
  }
  EXPECT_GT(wrong, 3);  // the chair is taken for something else from some views
  EXPECT_LE(near_changes, 4);
  EXPECT_GE(far_changes, 8);
  // The systematic part holds from every direction.
  for (uint64_t seed = 0; seed < 20; ++seed) {
    host::SimulatedNetworkOptions o = seeded(seed);
    o.systematic_share = 1;
    host::SimulatedNetworkSegmenter sim(label_map(), classes, o);
    EXPECT_EQ(object_verdict(sim.segment(object_before_wall(3, 20.0), 0)),
              object_verdict(sim.segment(object_before_wall(3, 200.0), 1)))
        << "seed " << seed;
  }
}

// rdfnet_lite takes desks for cabinets (78% of desk pixels on synth seed
// 201); so does the simulated network, from most views and seeds.
TEST(SimulatedNetwork, MistakesFollowRdfnetLitesConfusions) {
  const ClassSet classes = ClassSet::scannet20();
  const size_t desk = *classes.index_of(14), cabinet = *classes.index_of(3);
  const host::ConfusionMatrix m = host::SimulatedNetworkSegmenter::built_in_confusion(classes);
  EXPECT_GT(m.probability(desk, cabinet), 0.7);
  EXPECT_LT(m.probability(desk, desk), 0.2);
  int cabinets = 0, views = 0;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    host::SimulatedNetworkSegmenter sim(label_map(), classes, seeded(seed));
    for (double turn : {0.0, 90.0, 180.0}) {
      cabinets += object_verdict(sim.segment(object_before_wall(2, turn), 0)) == cabinet;
      ++views;
    }
  }
  EXPECT_GT(cabinets, views / 2);
}

host::SimulatedNetworkOptions only_bleeding() {
  host::SimulatedNetworkOptions o;
  o.object_error_scale = o.object_near_error = o.object_far_error = 0;
  o.near_error = o.mid_error = o.far_error = 0;
  o.bleed_pixels = 8;  // 2 pixels at 160 wide
  o.bleed_share = 1;
  return o;
}

// At a depth step the nearer object's label spills onto the wall behind,
// by the radius, never the other way.
TEST(SimulatedNetwork, LabelsBleedOntoTheFartherSideOfADepthStep) {
  host::SimulatedNetworkSegmenter sim(label_map(), ClassSet::scannet20(), only_bleeding());
  const ClassConfidences c = sim.segment(object_before_wall(3, 0.0), 0);
  const uint32_t chair = 4, wall = 0;
  for (uint32_t v = 0; v < kHeight; ++v)
    for (uint32_t u = 0; u < kWidth; ++u) {
      const bool inside = u >= 55 && u < 105 && v >= 40 && v < 80;
      const bool grown = u + 2 >= 55 && u < 107 && v + 2 >= 40 && v < 82;
      ASSERT_EQ(host::argmax_class(c, v * kWidth + u), grown ? chair : wall) << u << "," << v << (inside ? " inside" : "");
    }
}

// A room's corner seen from inside: two planes meeting at u = 80 with
// normals more than 90 degrees apart and no depth step. One of the two
// objects' labels (the same for every view) spills across by the radius.
TEST(SimulatedNetwork, LabelsBleedAcrossCreases) {
  int left_won = 0, right_won = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    host::SimulatedNetworkOptions o = only_bleeding();
    o.seed = seed;
    host::SimulatedNetworkSegmenter sim(label_map(), ClassSet::scannet20(), o);
    Frame f = object_before_wall(3, 0.0);
    f.label_width = kWidth;
    f.label_height = kHeight;
    f.labels.assign(kWidth * kHeight, 1);
    f.instances.assign(kWidth * kHeight, 1);
    for (uint32_t v = 0; v < kHeight; ++v)
      for (uint32_t u = 0; u < kWidth; ++u) {
        f.depth[v * kWidth + u] = static_cast<uint16_t>(2000 + 20 * std::abs(static_cast<int>(u) - 80));
        if (u >= 80) f.labels[v * kWidth + u] = 3, f.instances[v * kWidth + u] = 3;
      }
    std::vector<uint32_t> changed;
    for (int turn : {0, 1}) {
      const ClassConfidences c = sim.segment(f, 0);
      uint32_t count = 0;
      for (uint32_t v = 10; v < kHeight - 10; ++v)
        for (uint32_t u = 0; u < kWidth; ++u) {
          const uint32_t truth = u >= 80 ? 4 : 0, got = host::argmax_class(c, v * kWidth + u).value();
          if (got == truth) continue;
          ++count;
          EXPECT_TRUE(u >= 78 && u < 82) << "seed " << seed << " at " << u << "," << v;
          (u < 80 ? right_won : left_won) += turn == 0;
        }
      changed.push_back(count);
      f.camera_to_world = object_before_wall(3, 150.0).camera_to_world;  // the same wins from afar
    }
    EXPECT_GT(changed[0], 0u) << "seed " << seed;
    EXPECT_EQ(changed[0], changed[1]) << "seed " << seed;
  }
  EXPECT_GT(left_won, 0);
  EXPECT_GT(right_won, 0);
}

TEST(SimulatedNetwork, NearAndFarDepthHurt) {
  host::SimulatedNetworkSegmenter sim(label_map(), ClassSet::scannet20());
  EXPECT_GT(sim.error_rate(0.3), 3 * sim.error_rate(2.0));
  EXPECT_GT(sim.error_rate(6.0), 3 * sim.error_rate(2.0));
  EXPECT_EQ(sim.error_rate(1.5), sim.options().mid_error);
  host::SimulatedNetworkOptions bad;
  bad.systematic_share = 1.5;
  EXPECT_THROW(host::SimulatedNetworkSegmenter(label_map(), ClassSet::scannet20(), bad), std::invalid_argument);
}

// FNV-1a over the bytes of the confidences.
uint64_t checksum(const ClassConfidences& c) {
  uint64_t h = 1469598103934665603ull;
  const auto* bytes = reinterpret_cast<const unsigned char*>(c.values.data());
  for (size_t i = 0; i < c.values.size() * sizeof(float); ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  return h;
}

// `simulated-independent` is the simulated segmenter of before the network
// took the name `simulated`: the same bytes as that class, and a pinned
// checksum. This frame's labels are twice the depth image's size, which the
// segmenter samples to depth first since ScanNet's sizes came (issue 22,
// item 3), so the checksum is the one of that change; on label images at
// depth size its output is the one before the rename.
TEST(SimulatedNetwork, SimulatedIndependentIsTheEarlierSegmenterUnchanged) {
  const ClassSet classes = ClassSet::scannet20();
  host::ScanInfo info;
  info.has_labels = true;
  const host::ScanNetLabelMap map = label_map();
  host::SimulatedSegmenterOptions o;
  o.seed = 7;
  host::SimulatedSegmenter direct(map, classes, o);
  auto named = host::make_segmenter("simulated-independent:7", info, classes, &map);
  EXPECT_EQ(named->describe(), "simulated-independent (seed 7, built-in confusions)");
  for (uint32_t index : {0u, 13u}) {
    const Frame f = object_before_wall(3, 0.0, index);
    EXPECT_EQ(named->segment(f, index).values, direct.segment(f, index).values) << index;
  }
  const ClassConfidences c = host::make_segmenter("simulated-independent", info, classes, &map)->segment(object_before_wall(3, 0.0, 5), 5);
  EXPECT_EQ(checksum(c), 0xad0d2ee65fba3376ull) << std::hex << checksum(c);
  EXPECT_EQ(host::make_segmenter("simulated:7", info, classes, &map)->describe(),
            "simulated network (seed 7, rdfnet_lite's confusions)");
}

}  // namespace
}  // namespace semfuse::test
