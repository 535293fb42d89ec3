// semfuse eval: the ScanNet benchmark protocol and the seeds' voxel
// protocols on hand-built cases whose TP/FP/FN are counted by hand (ignored
// ground-truth classes, unknown predictions, vertices beyond the distance
// bound, classes absent from both sides), the nearest-point grid against
// brute force, the outputs (benchmark .txt, eval.json, confusion PNG), one
// error per bad input, and a synthetic scan's ground truth scored against
// itself and against perturbed labels.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <tuple>

#include <opencv2/imgcodecs.hpp>

#include "host/eval/confusion_image.h"
#include "host/eval/label_transfer.h"
#include "host/eval/labelled_points.h"
#include "host/eval/point_grid.h"
#include "host/eval/scannet_benchmark.h"
#include "host/eval/scene_evaluation.h"
#include "host/eval/semantic_confusion.h"
#include "host/eval/voxel_evaluation.h"
#include "host/scan/class_names.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_annotations.h"
#include "host/synth/synthetic_scan.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using host::ClassScore;
using host::LabelledPoints;
using host::SemanticConfusion;

// Folders the tests wrote, removed after the last test unless one failed
// (then they are left to look at).
class ScratchFolders : public testing::Environment {
 public:
  void TearDown() override {
    if (!testing::UnitTest::GetInstance()->Passed()) return;
    std::error_code ec;
    for (const fs::path& d : dirs) fs::remove_all(d, ec);
  }
  std::vector<fs::path> dirs;
};
ScratchFolders* const scratch = static_cast<ScratchFolders*>(testing::AddGlobalTestEnvironment(new ScratchFolders));

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("semfuse-test-eval-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  scratch->dirs.push_back(dir);
  return dir;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// An ascii PLY with whatever vertex properties a case needs.
void write_ascii_ply(const fs::path& path, const std::vector<std::string>& properties,
                     const std::vector<std::vector<double>>& rows) {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\nelement vertex " << rows.size() << "\n";
  for (const std::string& p : properties) s << "property " << p << "\n";
  s << "end_header\n";
  s.precision(10);
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) s << (i ? " " : "") << row[i];
    s << "\n";
  }
  write_text(path, s.str());
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const host::ScanError& e) {
    return e.what();
  }
  return "no ScanError";
}

// ---------------------------------------------------------------- references

// evaluate_semantic_label.py, line for line: a square matrix indexed by
// nyu40 id, GT rows outside VALID_CLASS_IDS skipped, FN = row sum - TP, FP =
// the column over the other valid rows. (The script's matrix stops at id 39;
// this one is wide enough for any id so predictions of 40 do not crash it.)
struct ScriptScores {
  std::map<uint16_t, double> iou;  // NaN where the script returns NaN
  std::map<uint16_t, std::tuple<uint64_t, uint64_t, uint64_t>> tp_fp_fn;
};

ScriptScores script_scores(const std::vector<uint16_t>& gt, const std::vector<uint16_t>& pred) {
  std::vector<uint16_t> valid;
  for (const auto& c : host::scannet20_classes()) valid.push_back(c.nyu40_id);
  auto is_valid = [&](uint16_t id) { return std::find(valid.begin(), valid.end(), id) != valid.end(); };
  const size_t n = 65536;
  std::map<std::pair<uint16_t, uint16_t>, uint64_t> confusion;
  for (size_t i = 0; i < gt.size(); ++i) {
    if (!is_valid(gt[i])) continue;
    confusion[{gt[i], pred[i]}] += 1;
  }
  ScriptScores out;
  for (uint16_t label : valid) {
    uint64_t tp = confusion[{label, label}];
    uint64_t row = 0;
    for (size_t c = 0; c < n; ++c) {
      auto it = confusion.find({label, static_cast<uint16_t>(c)});
      if (it != confusion.end()) row += it->second;
    }
    uint64_t fn = row - tp;
    uint64_t fp = 0;
    for (uint16_t other : valid) {
      if (other == label) continue;
      auto it = confusion.find({other, label});
      if (it != confusion.end()) fp += it->second;
    }
    const uint64_t denominator = tp + fp + fn;
    out.iou[label] = denominator == 0 ? std::nan("") : static_cast<double>(tp) / static_cast<double>(denominator);
    out.tp_fp_fn[label] = {tp, fp, fn};
  }
  return out;
}

// Seed 002's voxel protocol with a std::map and plain loops.
struct ReferenceVoxelScores {
  std::map<uint16_t, std::pair<uint64_t, uint64_t>> correct_and_total;  // per GT class
  std::map<uint16_t, uint64_t> predicted;                                 // counted voxels predicted as class
  uint64_t counted = 0, correct = 0;
};

ReferenceVoxelScores reference_voxels(const LabelledPoints& gt, const LabelledPoints& pred, double voxel) {
  std::set<uint16_t> valid;
  for (const auto& c : host::scannet20_classes()) valid.insert(c.nyu40_id);
  using Key = std::tuple<int64_t, int64_t, int64_t>;
  auto vote = [&](const LabelledPoints& points) {
    std::map<Key, std::map<uint16_t, uint64_t>> votes;
    for (size_t i = 0; i < points.size(); ++i) {
      Key k{static_cast<int64_t>(std::floor(points.positions[3 * i] / voxel)),
            static_cast<int64_t>(std::floor(points.positions[3 * i + 1] / voxel)),
            static_cast<int64_t>(std::floor(points.positions[3 * i + 2] / voxel))};
      const uint16_t l = valid.count(points.labels[i]) ? points.labels[i] : 0;
      votes[k][l] += 1;
    }
    std::map<Key, uint16_t> label;
    for (const auto& [k, counts] : votes) {
      uint16_t best = 0;
      uint64_t most = 0;
      for (const auto& [l, n] : counts) {  // ascending labels: ties keep the smaller
        if (n > most) {
          most = n;
          best = l;
        }
      }
      label[k] = best;
    }
    return label;
  };
  const auto g = vote(gt), p = vote(pred);
  ReferenceVoxelScores out;
  for (const auto& [k, l] : g) {
    if (l == 0) continue;
    const auto it = p.find(k);
    if (it == p.end()) continue;
    ++out.counted;
    auto& [correct, total] = out.correct_and_total[l];
    ++total;
    if (it->second == l) {
      ++correct;
      ++out.correct;
    }
    out.predicted[it->second] += 1;
  }
  return out;
}

// ---------------------------------------------------------------- the hand case
//
// Eleven ground-truth vertices and what is predicted for them:
//
//   vertex  0  1  2  3  4  5  6  7  8   9  10
//   GT      1  1  1  1  2  2  2  0  22  5  1     (0 unannotated, 22 ceiling: not scored)
//   pred    1  1  2  -  2  2  1  2  1   40 3     (- nothing within the bound; 40 not scored)
//
//   wall (1):    TP 2 (v0 v1)  FN 3 (v2 v3 v10)  FP 1 (v6)       IoU 2/6
//   floor (2):   TP 2 (v4 v5)  FN 1 (v6)         FP 1 (v2)       IoU 2/4   (v7 ignored)
//   chair (5):   TP 0          FN 1 (v9 unknown) FP 0            IoU 0
//   cabinet (3): TP 0          FN 0              FP 1 (v10)      IoU 0
//   the 16 other classes: absent from both, NaN, not in the mean
//   mIoU = (1/3 + 1/2 + 0 + 0) / 4; 9 vertices scored, 2 ignored; accuracy 4/9
const std::vector<uint16_t> kHandGt = {1, 1, 1, 1, 2, 2, 2, 0, 22, 5, 1};
const std::vector<uint16_t> kHandPred = {1, 1, 2, 0, 2, 2, 1, 2, 1, 40, 3};

TEST(SemanticConfusion, HandCountedIoUs) {
  SemanticConfusion c = SemanticConfusion::scannet20();
  host::accumulate_vertex_labels(c, kHandGt, kHandPred);
  EXPECT_EQ(c.scored(), 9u);
  EXPECT_EQ(c.ignored(), 2u);
  const ClassScore wall = c.score(*c.index_of(1)), floor = c.score(*c.index_of(2));
  const ClassScore chair = c.score(*c.index_of(5)), cabinet = c.score(*c.index_of(3));
  EXPECT_EQ(std::tie(wall.tp, wall.fp, wall.fn), std::make_tuple(2ull, 1ull, 3ull));
  EXPECT_DOUBLE_EQ(wall.iou, 2.0 / 6.0);
  EXPECT_EQ(std::tie(floor.tp, floor.fp, floor.fn), std::make_tuple(2ull, 1ull, 1ull));
  EXPECT_DOUBLE_EQ(floor.iou, 0.5);
  EXPECT_EQ(std::tie(chair.tp, chair.fp, chair.fn), std::make_tuple(0ull, 0ull, 1ull));
  EXPECT_EQ(chair.iou, 0.0);
  EXPECT_EQ(std::tie(cabinet.tp, cabinet.fp, cabinet.fn), std::make_tuple(0ull, 1ull, 0ull));
  EXPECT_EQ(cabinet.iou, 0.0);
  EXPECT_TRUE(std::isnan(cabinet.accuracy));  // no cabinet in the ground truth
  // The unknown column holds v3 (no prediction) and v9 (40).
  EXPECT_EQ(c.at(*c.index_of(1), c.unknown_column()), 1u);
  EXPECT_EQ(c.at(*c.index_of(5), c.unknown_column()), 1u);
  size_t nan = 0;
  for (const ClassScore& s : c.scores()) nan += std::isnan(s.iou);
  EXPECT_EQ(nan, 16u);
  EXPECT_EQ(c.iou_class_count(), 4u);
  EXPECT_DOUBLE_EQ(c.mean_iou(), (1.0 / 3.0 + 0.5) / 4.0);
  EXPECT_DOUBLE_EQ(c.global_accuracy(), 4.0 / 9.0);
  // Per-class accuracy over classes in the ground truth: wall 2/5, floor 2/3, chair 0/1.
  EXPECT_DOUBLE_EQ(c.mean_class_accuracy(), (0.4 + 2.0 / 3.0 + 0.0) / 3.0);
  EXPECT_NEAR(c.weighted_class_accuracy(), c.global_accuracy(), 1e-12);
}

TEST(SemanticConfusion, MatchesTheBenchmarkScriptOnRandomLabels) {
  std::mt19937 rng(7);
  // Mostly benchmark classes, some ignored ids (0, 13, 22, 40) on both sides.
  const std::vector<uint16_t> pool = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 16, 22, 24, 28, 33, 34, 36, 39, 40};
  std::uniform_int_distribution<size_t> pick(0, pool.size() - 1);
  std::vector<uint16_t> gt(5000), pred(5000);
  for (size_t i = 0; i < gt.size(); ++i) {
    gt[i] = pool[pick(rng)];
    // Right about half the time.
    pred[i] = rng() % 2 ? gt[i] : pool[pick(rng)];
  }
  SemanticConfusion c = SemanticConfusion::scannet20();
  host::accumulate_vertex_labels(c, gt, pred);
  const ScriptScores script = script_scores(gt, pred);
  for (const ClassScore& s : c.scores()) {
    const auto [tp, fp, fn] = script.tp_fp_fn.at(s.id);
    EXPECT_EQ(s.tp, tp) << s.id;
    EXPECT_EQ(s.fp, fp) << s.id;
    EXPECT_EQ(s.fn, fn) << s.id;
    EXPECT_DOUBLE_EQ(s.iou, script.iou.at(s.id)) << s.id;
  }
}

TEST(SemanticConfusion, RejectsBadClassListsAndLengths) {
  EXPECT_THROW(SemanticConfusion({}), std::invalid_argument);
  EXPECT_THROW(SemanticConfusion({1, 2, 1}), std::invalid_argument);
  EXPECT_THROW(SemanticConfusion({0, 1}), std::invalid_argument);
  SemanticConfusion c = SemanticConfusion::scannet20();
  EXPECT_THROW(host::accumulate_vertex_labels(c, std::vector<uint16_t>{1, 2}, std::vector<uint16_t>{1}),
               std::invalid_argument);
  // Nothing scored: every score NaN, no crash.
  EXPECT_TRUE(std::isnan(c.mean_iou()));
  EXPECT_TRUE(std::isnan(c.global_accuracy()));
  EXPECT_TRUE(std::isnan(c.mean_class_accuracy()));
}

// ---------------------------------------------------------------- nearest points

uint32_t brute_nearest(const std::vector<float>& points, float x, float y, float z, double bound, double* distance) {
  double best = std::numeric_limits<double>::infinity();
  uint32_t index = UINT32_MAX;
  for (size_t i = 0; i < points.size() / 3; ++i) {
    const double dx = double(points[3 * i]) - x, dy = double(points[3 * i + 1]) - y, dz = double(points[3 * i + 2]) - z;
    const double d = dx * dx + dy * dy + dz * dz;
    if (d <= bound * bound && d < best) {
      best = d;
      index = static_cast<uint32_t>(i);
    }
  }
  *distance = std::sqrt(best);
  return index;
}

TEST(PointGrid, MatchesBruteForceAtSeveralBounds) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  // A dense patch (so the grid shrinks its cells for the big bound), a
  // sparse cloud, and exact duplicates (lowest index must win).
  std::vector<float> points;
  for (int i = 0; i < 3000; ++i) {
    points.insert(points.end(), {0.1f * u(rng), 0.1f * u(rng), 0.0f});
  }
  for (int i = 0; i < 1000; ++i) points.insert(points.end(), {u(rng), u(rng), u(rng)});
  for (int i = 0; i < 50; ++i) points.insert(points.end(), {points[3 * i], points[3 * i + 1], points[3 * i + 2]});
  std::vector<float> queries;
  for (int i = 0; i < 1500; ++i) queries.insert(queries.end(), {1.3f * u(rng), 1.3f * u(rng), 1.3f * u(rng)});
  for (int i = 0; i < 300; ++i) queries.insert(queries.end(), {0.12f * u(rng), 0.12f * u(rng), 0.01f * u(rng)});
  for (int i = 0; i < 50; ++i) queries.insert(queries.end(), {points[3 * i], points[3 * i + 1], points[3 * i + 2]});
  queries.insert(queries.end(), {50.0f, 50.0f, 50.0f});  // far outside everything

  for (const double bound : {0.02, 0.05, 0.3, 2.0}) {
    const host::PointGrid grid(points, bound);
    if (bound == 2.0) {
      EXPECT_LT(grid.cell_size(), bound);  // dense patch: cells were shrunk
    }
    size_t found = 0;
    for (size_t q = 0; q < queries.size() / 3; ++q) {
      double distance = 0;
      const uint32_t expected = brute_nearest(points, queries[3 * q], queries[3 * q + 1], queries[3 * q + 2], bound, &distance);
      const auto hit = grid.nearest(queries[3 * q], queries[3 * q + 1], queries[3 * q + 2]);
      if (expected == UINT32_MAX) {
        EXPECT_FALSE(hit.has_value()) << "bound " << bound << " query " << q;
        continue;
      }
      ++found;
      ASSERT_TRUE(hit.has_value()) << "bound " << bound << " query " << q;
      EXPECT_EQ(hit->index, expected) << "bound " << bound << " query " << q;
      EXPECT_DOUBLE_EQ(hit->distance, distance);
    }
    EXPECT_GT(found, 50u) << bound;
  }
}

TEST(PointGrid, BoundIsInclusiveAndChecked) {
  const std::vector<float> points = {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f};
  const host::PointGrid grid(points, 0.25);
  ASSERT_TRUE(grid.nearest(0.25f, 0.0f, 0.0f).has_value());  // exactly at the bound
  EXPECT_EQ(grid.nearest(0.25f, 0.0f, 0.0f)->index, 0u);
  EXPECT_FALSE(grid.nearest(0.5f, 0.0f, 0.0f).has_value());
  EXPECT_FALSE(grid.nearest(0.2500001f, 0.0f, 0.0f).has_value());
  EXPECT_EQ(grid.nearest(0.8f, 0.0f, 0.0f)->index, 1u);
  EXPECT_FALSE(host::PointGrid({}, 0.05).nearest(0, 0, 0).has_value());
  EXPECT_THROW(host::PointGrid(points, 0.0), std::invalid_argument);
  EXPECT_THROW(host::PointGrid(points, std::nan("")), std::invalid_argument);
  const std::vector<float> bad = {0.0f, std::nanf(""), 0.0f};
  EXPECT_THROW(host::PointGrid(bad, 0.05), std::invalid_argument);
}

TEST(LabelTransfer, NearestWithinTheBoundElseZero) {
  LabelledPoints source;
  source.positions = {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 1.0f, 0.04f, 0.0f};
  source.labels = {5, 7, 9};
  // Target 0 is 3 cm from source 0; target 1 is 1 cm from source 1 and 3 cm
  // from source 2; target 2 is 6 cm from source 1 and 7.2 cm from source 2;
  // target 3 is a metre from everything.
  const std::vector<float> targets = {0.03f, 0.0f, 0.0f, 1.0f, 0.01f, 0.0f, 1.06f, 0.0f, 0.0f, 1.0f, 1.06f, 0.0f};
  const host::LabelTransfer t = host::transfer_nearest_labels(targets, source, 0.05);
  EXPECT_EQ(t.labels, (std::vector<uint16_t>{5, 7, 0, 0}));
  EXPECT_EQ(t.matched, 2u);
  EXPECT_FALSE(t.same_vertices);
  EXPECT_NEAR(t.mean_distance, 0.02, 1e-6);
  // A larger bound reaches target 2 (6 cm from source 1).
  EXPECT_EQ(host::transfer_nearest_labels(targets, source, 0.07).labels, (std::vector<uint16_t>{5, 7, 7, 0}));
}

TEST(LabelTransfer, SameVerticesAreTakenVertexForVertex) {
  // Two coincident vertices with different labels (as at a wall/floor seam):
  // a nearest-point rule would give both the first one's label.
  LabelledPoints source;
  source.positions = {0, 0, 0, 0, 0, 0, 1, 0, 0};
  source.labels = {1, 2, 3};
  const host::LabelTransfer same = host::transfer_nearest_labels(source.positions, source, 0.05);
  EXPECT_TRUE(same.same_vertices);
  EXPECT_EQ(same.labels, source.labels);
  std::vector<float> moved = source.positions;
  moved[6] = 1.001f;
  const host::LabelTransfer near = host::transfer_nearest_labels(moved, source, 0.05);
  EXPECT_FALSE(near.same_vertices);
  EXPECT_EQ(near.labels, (std::vector<uint16_t>{1, 1, 3}));
}

// ---------------------------------------------------------------- voxels

TEST(VoxelLabels, MajorityVoteWithTiesToTheSmallerId) {
  // Five voxels of 0.1 m: {1,1,2} -> 1; {2,1} -> tie -> 1; {0,0,1} -> 0;
  // {22,22,5} -> 22 is not scored, so 0 wins; {40,40,5} -> 0 (unknown).
  std::vector<float> p;
  std::vector<uint16_t> l;
  auto put = [&](float x, uint16_t label) {
    p.insert(p.end(), {x, 0.05f, 0.05f});
    l.push_back(label);
  };
  for (uint16_t label : {1, 1, 2}) put(0.01f, label);
  for (uint16_t label : {2, 1}) put(0.12f, label);
  for (uint16_t label : {0, 0, 1}) put(0.25f, label);
  for (uint16_t label : {22, 22, 5}) put(0.31f, label);
  for (uint16_t label : {40, 40, 5}) put(-0.05f, label);  // voxel -1
  SemanticConfusion ids = SemanticConfusion::scannet20();
  const host::VoxelLabels v = host::voxelize_labels(p, l, 0.1, ids.class_ids());
  ASSERT_EQ(v.keys.size(), 5u);
  // Keys ascend with x here (same y and z): voxel -1, 0, 1, 2, 3.
  EXPECT_EQ(v.labels, (std::vector<uint16_t>{0, 1, 1, 0, 0}));
  EXPECT_EQ(v.points, (std::vector<uint32_t>{3, 3, 2, 3, 3}));
  EXPECT_THROW(host::voxelize_labels(p, l, 0.0, ids.class_ids()), std::invalid_argument);
  EXPECT_THROW(host::voxelize_labels(p, std::vector<uint16_t>{1}, 0.1, ids.class_ids()), std::invalid_argument);
}

TEST(VoxelEvaluation, HandCountedAccuracyAndIoU) {
  // Ground truth, voxels of 0.1 m along x:
  //   voxel 0: {1,1}      -> wall      predicted {1}       -> wall    correct
  //   voxel 1: {1}        -> wall      predicted {2,2,1}   -> floor   wrong
  //   voxel 2: {2,2,5}    -> floor     predicted {2}       -> floor   correct
  //   voxel 3: {0,0,2}    -> unannotated (skipped)          predicted {2}
  //   voxel 4: {5}        -> chair     predicted {0}       -> unknown wrong
  //   voxel 5: {2}        -> floor     nothing predicted   (skipped)
  //   voxel 6: nothing                 predicted {1}       (skipped)
  // Counted 4: wall 1/2, floor 1/1, chair 0/1. IoU wall 1/2 (FN 1), floor
  // 1/2 (FP 1), chair 0; mIoU 1/3; accuracy 2/4; mAcc (1/2 + 1 + 0) / 3.
  LabelledPoints gt, pred;
  auto put = [](LabelledPoints& s, int voxel, std::initializer_list<uint16_t> labels) {
    float x = 0.1f * voxel + 0.02f;
    for (uint16_t l : labels) {
      s.positions.insert(s.positions.end(), {x, 0.03f, 0.03f});
      s.labels.push_back(l);
      x += 0.01f;
    }
  };
  put(gt, 0, {1, 1});
  put(gt, 1, {1});
  put(gt, 2, {2, 2, 5});
  put(gt, 3, {0, 0, 2});
  put(gt, 4, {5});
  put(gt, 5, {2});
  put(pred, 0, {1});
  put(pred, 1, {2, 2, 1});
  put(pred, 2, {2});
  put(pred, 3, {2});
  put(pred, 4, {0});
  put(pred, 6, {1});
  const host::VoxelEvaluation v =
      host::evaluate_voxels(gt, pred, 0.1, SemanticConfusion::scannet20().class_ids());
  EXPECT_EQ(v.gt_voxels, 6u);
  EXPECT_EQ(v.gt_unannotated, 1u);
  EXPECT_EQ(v.gt_without_prediction, 1u);
  EXPECT_EQ(v.predicted_voxels, 6u);
  EXPECT_EQ(v.predicted_without_gt, 1u);
  EXPECT_EQ(v.counted, 4u);
  const SemanticConfusion& c = v.confusion;
  EXPECT_DOUBLE_EQ(c.global_accuracy(), 0.5);
  EXPECT_DOUBLE_EQ(c.mean_class_accuracy(), (0.5 + 1.0 + 0.0) / 3.0);
  EXPECT_DOUBLE_EQ(c.score(*c.index_of(1)).iou, 0.5);
  EXPECT_DOUBLE_EQ(c.score(*c.index_of(2)).iou, 0.5);
  EXPECT_EQ(c.score(*c.index_of(5)).iou, 0.0);
  EXPECT_DOUBLE_EQ(c.mean_iou(), 1.0 / 3.0);
  // Seed 000's weighted accuracy: shares 2/4, 1/4, 1/4 times 1/2, 1, 0.
  EXPECT_DOUBLE_EQ(c.weighted_class_accuracy(), 0.5 * 0.5 + 0.25 * 1.0 + 0.25 * 0.0);
}

// ---------------------------------------------------------------- a whole scene by hand

// The hand case as files: ground-truth vertex i at x = 1.2 i (a voxel corner
// of both the 5 cm and the 4.8 cm grid, plus 1 cm), the prediction 2 mm
// further along x, except vertex 3's, 20 cm away: beyond the 5 cm bound.
struct HandScene {
  fs::path scan, prediction, out;
};

HandScene write_hand_scene(const std::string& name) {
  const fs::path root = fresh_dir(name);
  HandScene s{root / "scene0001_00", root / "pred.ply", root / "out"};
  fs::create_directories(s.scan);
  host::ScanNetMesh gt, pred;
  for (size_t i = 0; i < kHandGt.size(); ++i) {
    const float x = 1.2f * static_cast<float>(i) + 0.01f;
    gt.positions.insert(gt.positions.end(), {x, 0.01f, 0.01f});
    pred.positions.insert(pred.positions.end(), {x + (i == 3 ? 0.2f : 0.002f), 0.01f, 0.01f});
  }
  gt.indices = {0, 1, 2};
  host::write_scannet_labels_ply(s.scan / "scene0001_00_vh_clean_2.labels.ply", gt, kHandGt);
  // Vertex 3's far prediction says wall; it must not reach vertex 3.
  std::vector<uint16_t> labels = kHandPred;
  labels[3] = 1;
  host::write_scannet_labels_ply(s.prediction, pred, labels);
  return s;
}

TEST(SceneEvaluation, HandSceneScoresWhatWasCounted) {
  const HandScene s = write_hand_scene("hand");
  host::SceneEvalOptions o;
  o.prediction = s.prediction;
  o.scan = s.scan;
  const host::SceneEvaluation e = host::evaluate_scene(o);
  EXPECT_EQ(e.scene, "scene0001_00");
  EXPECT_EQ(e.gt_vertices, 11u);
  EXPECT_EQ(e.transfer.matched, 10u);
  EXPECT_EQ(e.transfer.labels, kHandPred);
  EXPECT_DOUBLE_EQ(e.benchmark->mean_iou(), (1.0 / 3.0 + 0.5) / 4.0);
  EXPECT_EQ(e.benchmark->ignored(), 2u);

  // Voxels (both grids): vertex 3's voxel has no prediction and its
  // prediction's voxel no ground truth; v7 and v8 are unannotated. Counted:
  // v0 v1 v2 v10 (wall, 2 of 4 right), v4 v5 v6 (floor, 2 of 3), v9 (chair,
  // unknown). IoU wall 2/(2+1+2), floor 2/(2+1+1), chair 0, cabinet 0 (one FP).
  for (const host::VoxelEvaluation* v : {&*e.voxels, &*e.seed000}) {
    EXPECT_EQ(v->counted, 8u);
    EXPECT_EQ(v->gt_unannotated, 2u);
    EXPECT_EQ(v->gt_without_prediction, 1u);
    EXPECT_EQ(v->predicted_without_gt, 1u);
    EXPECT_DOUBLE_EQ(v->confusion.global_accuracy(), 4.0 / 8.0);
    EXPECT_DOUBLE_EQ(v->confusion.mean_class_accuracy(), (0.5 + 2.0 / 3.0 + 0.0) / 3.0);
    EXPECT_DOUBLE_EQ(v->confusion.mean_iou(), (0.4 + 0.5 + 0.0 + 0.0) / 4.0);
  }
  EXPECT_DOUBLE_EQ(e.voxels->voxel_size, 0.05);
  EXPECT_DOUBLE_EQ(e.seed000->voxel_size, 0.048);
  EXPECT_DOUBLE_EQ(e.seed000->confusion.weighted_class_accuracy(), 0.5 * 0.5 + 3.0 / 8.0 * 2.0 / 3.0 + 0.0);

  // A bound of 25 cm lets vertex 3 take the far wall label: one more TP.
  o.max_distance = 0.25;
  const host::SceneEvaluation wide = host::evaluate_scene(o);
  EXPECT_EQ(wide.transfer.labels[3], 1);
  EXPECT_DOUBLE_EQ(wide.benchmark->score(0).iou, 3.0 / 6.0);
}

TEST(SceneEvaluation, WritesTheBenchmarkFileJsonAndConfusionPng) {
  const HandScene s = write_hand_scene("outputs");
  host::SceneEvalOptions o;
  o.prediction = s.prediction;
  o.scan = s.scan;
  const host::SceneEvaluation e = host::evaluate_scene(o);
  const host::SceneEvalOutputs out = host::scene_eval_outputs(s.out, e.scene);
  host::write_scene_evaluation(e, out);
  EXPECT_EQ(out.benchmark_labels, s.out / "eval" / "scene0001_00.txt");
  EXPECT_EQ(host::read_benchmark_labels(out.benchmark_labels), kHandPred);
  for (const auto& entry : fs::recursive_directory_iterator(s.out)) {
    EXPECT_EQ(entry.path().string().find(".partial"), std::string::npos) << entry.path();
  }

  std::ifstream json_file(out.json);
  const nlohmann::json j = nlohmann::json::parse(json_file);
  EXPECT_EQ(j["scene"], "scene0001_00");
  EXPECT_DOUBLE_EQ(j["scannet"]["miou"].get<double>(), (1.0 / 3.0 + 0.5) / 4.0);
  EXPECT_EQ(j["scannet"]["classes_in_miou"], 4);
  EXPECT_EQ(j["scannet"]["vertices"]["ignored"], 2);
  EXPECT_EQ(j["scannet"]["transfer"]["unmatched"], 1);
  const nlohmann::json& classes = j["scannet"]["classes"];
  ASSERT_EQ(classes.size(), 20u);
  EXPECT_EQ(classes[0]["name"], "wall");
  EXPECT_EQ(classes[0]["tp"], 2);
  EXPECT_EQ(classes[0]["fn"], 3);
  EXPECT_EQ(classes[0]["fp"], 1);
  EXPECT_TRUE(classes[5]["iou"].is_null());  // sofa: in neither
  EXPECT_EQ(classes[14]["name"], "refrigerator");
  EXPECT_EQ(j["scannet"]["confusion"]["columns"].size(), 21u);
  EXPECT_EQ(j["scannet"]["confusion"]["columns"][20], "unknown");
  EXPECT_DOUBLE_EQ(j["voxel"]["global_accuracy"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["seed000"]["unweighted_accuracy"].get<double>(), (0.5 + 2.0 / 3.0) / 3.0);
  EXPECT_DOUBLE_EQ(j["seed000"]["classes"][0]["share"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["parameters"]["max_distance"].get<double>(), 0.05);
  EXPECT_EQ(j["ground_truth"]["files"]["labels_mesh"],
            fs::absolute(s.scan / "scene0001_00_vh_clean_2.labels.ply").lexically_normal().string());
  EXPECT_EQ(j["prediction"]["file"], fs::absolute(s.prediction).lexically_normal().string());

  // The picture: as drawn in memory, rows of classes with ground truth
  // coloured by their fractions, rows without it grey.
  const cv::Mat png = cv::imread(out.confusion_png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  const std::vector<std::string> names = host::scored_class_names(*e.benchmark);
  const host::ConfusionLayout layout = host::confusion_layout(*e.benchmark, names, "");
  auto centre = [&](size_t row, size_t column) {
    return png.at<cv::Vec3b>(layout.top + static_cast<int>(row) * layout.cell + 3,
                             layout.left + static_cast<int>(column) * layout.cell + 3);
  };
  const cv::Vec3b floor_floor = centre(1, 1), floor_wall = centre(1, 0), wall_cabinet = centre(0, 2);
  const cv::Vec3b sofa_sofa = centre(5, 5), wall_unknown = centre(0, 20), chair_unknown = centre(4, 20);
  EXPECT_LT(floor_floor[2], floor_wall[2]);  // 2/3 of floor is darker than 1/3
  EXPECT_LT(floor_wall[2], 250);
  EXPECT_LT(wall_cabinet[2], 250);           // 1/5 of wall
  EXPECT_EQ(sofa_sofa, cv::Vec3b(215, 215, 215));
  EXPECT_LT(chair_unknown[2], wall_unknown[2]);  // all of chair vs 1/5 of wall
  EXPECT_EQ(centre(1, 20), cv::Vec3b(255, 255, 255));
}

TEST(SceneEvaluation, OneClearErrorPerBadInput) {
  const HandScene s = write_hand_scene("errors");
  host::SceneEvalOptions o;
  o.scan = s.scan;

  o.prediction = s.out / "mesh.ply";
  EXPECT_NE(error_of([&] { host::evaluate_scene(o); }).find((s.out / "mesh.ply").string() + ": no such file"),
            std::string::npos);

  const fs::path no_label = s.out.parent_path() / "no-label.ply";
  write_ascii_ply(no_label, {"float x", "float y", "float z"}, {{0, 0, 0}});
  o.prediction = no_label;
  EXPECT_NE(error_of([&] { host::evaluate_scene(o); }).find(no_label.string() + ": no vertex property 'label'"),
            std::string::npos);

  const fs::path bad_label = s.out.parent_path() / "bad-label.ply";
  write_ascii_ply(bad_label, {"float x", "float y", "float z", "float label"}, {{0, 0, 0, 1}, {1, 0, 0, 2.5}});
  o.prediction = bad_label;
  EXPECT_NE(error_of([&] { host::evaluate_scene(o); }).find(bad_label.string() + ": vertex 1: label 2.5"),
            std::string::npos);

  const fs::path bad_position = s.out.parent_path() / "bad-position.ply";
  write_ascii_ply(bad_position, {"double x", "double y", "double z", "ushort label"}, {{0, 1e300, 0, 1}});
  o.prediction = bad_position;
  EXPECT_NE(error_of([&] { host::evaluate_scene(o); }).find(bad_position.string() + ": vertex 0 has a non-finite"),
            std::string::npos);

  // A label the benchmark does not score is read (and counts as unknown).
  const fs::path odd = s.out.parent_path() / "odd-label.ply";
  write_ascii_ply(odd, {"float x", "float y", "float z", "ushort label"}, {{0.01, 0.01, 0.01, 1000}});
  EXPECT_EQ(host::read_labelled_points_ply(odd).labels, std::vector<uint16_t>{1000});

  o.prediction = s.prediction;
  const fs::path empty_scan = s.out.parent_path() / "scene0009_00";
  fs::create_directories(empty_scan);
  o.scan = empty_scan;
  EXPECT_NE(error_of([&] { host::evaluate_scene(o); }).find("no ground-truth mesh"), std::string::npos);

  // A mesh without labels (and no aggregation) is no ground truth to score against.
  host::ScanNetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  mesh.indices = {0, 1, 2};
  host::write_scannet_mesh_ply(empty_scan / "scene0009_00_vh_clean_2.ply", mesh);
  EXPECT_NE(error_of([&] { host::evaluate_scene(o); }).find(empty_scan.string() + ": no ground-truth labels"),
            std::string::npos);

  o.scan = s.out.parent_path() / "missing";
  EXPECT_NE(error_of([&] { host::evaluate_scene(o); }).find("missing: no such file or folder"), std::string::npos);

  o.scan = s.scan;
  o.max_distance = -1;
  EXPECT_THROW(host::evaluate_scene(o), std::invalid_argument);
}

TEST(BenchmarkLabels, ReadsWhatItWritesAndNamesBadLines) {
  const fs::path dir = fresh_dir("txt");
  const std::vector<uint16_t> labels = {0, 1, 39, 40, 65535};
  host::write_benchmark_labels(dir / "a.txt", labels);
  std::ifstream in(dir / "a.txt");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), "0\n1\n39\n40\n65535\n");
  EXPECT_EQ(host::read_benchmark_labels(dir / "a.txt"), labels);
  write_text(dir / "b.txt", "1\n2\nwall\n");
  EXPECT_NE(error_of([&] { host::read_benchmark_labels(dir / "b.txt"); }).find("b.txt: line 3: 'wall'"),
            std::string::npos);
}

// ---------------------------------------------------------------- a synthetic scan

class EvalSynthetic : public GpuTest {};

TEST_F(EvalSynthetic, GroundTruthScoresOneAndPerturbedLabelsScoreWhatTheyShould) {
  const fs::path root = fresh_dir("synth");
  host::synth::SynthOptions so;
  so.out_dir = root;
  so.name = "scene0000_00";
  so.frames = 1;
  so.width = 160;
  so.height = 120;
  so.seed = 5;
  const host::synth::SynthSummary summary = host::synth::write_synthetic_scan(ctx(), so);
  // The whole room as the ground truth (one frame sees a corner of it), so
  // that all 20 classes and the ceiling are scored: labels.ply and the mesh
  // replaced by the complete ones; segs and aggregation, which describe the
  // observed mesh, go (no instances are scored here).
  const fs::path labels_ply = summary.scene_dir / "scene0000_00_vh_clean_2.labels.ply";
  fs::copy_file(summary.scene_dir / "scene0000_00_complete.labels.ply", labels_ply, fs::copy_options::overwrite_existing);
  fs::copy_file(summary.scene_dir / "scene0000_00_complete.ply", summary.scene_dir / "scene0000_00_vh_clean_2.ply",
                fs::copy_options::overwrite_existing);
  fs::remove(summary.scene_dir / "scene0000_00_vh_clean_2.0.010000.segs.json");
  fs::remove(summary.scene_dir / "scene0000_00.aggregation.json");

  host::SceneEvalOptions o;
  o.prediction = labels_ply;
  o.scan = summary.scene_dir;
  const host::SceneEvaluation self = host::evaluate_scene(o);
  EXPECT_TRUE(self.transfer.same_vertices);
  EXPECT_EQ(self.benchmark->iou_class_count(), 20u);  // the room has all 20 classes
  EXPECT_EQ(self.benchmark->mean_iou(), 1.0);
  EXPECT_EQ(self.voxels->confusion.mean_iou(), 1.0);
  EXPECT_EQ(self.voxels->confusion.global_accuracy(), 1.0);
  EXPECT_DOUBLE_EQ(self.seed000->confusion.weighted_class_accuracy(), 1.0);  // a sum of shares
  EXPECT_EQ(self.seed000->confusion.mean_class_accuracy(), 1.0);
  EXPECT_GT(self.benchmark->ignored(), 0u);  // the ceiling is no benchmark class

  // Perturb: every 3rd chair vertex becomes table, every 5th wall vertex
  // unlabelled, every 7th floor vertex ceiling (22, no benchmark class).
  const host::ScanNetLabeledMesh gt = host::read_scannet_labels_ply(labels_ply);
  std::vector<uint16_t> perturbed = gt.labels;
  size_t chairs = 0, walls = 0, floors = 0;
  for (uint16_t& l : perturbed) {
    if (l == 5 && chairs++ % 3 == 0) l = 7;
    else if (l == 1 && walls++ % 5 == 0) l = 0;
    else if (l == 2 && floors++ % 7 == 0) l = 22;
  }
  const fs::path perturbed_ply = root / "perturbed.ply";
  host::write_scannet_labels_ply(perturbed_ply, gt.mesh, perturbed);
  o.prediction = perturbed_ply;
  const host::SceneEvaluation e = host::evaluate_scene(o);

  const ScriptScores script = script_scores(gt.labels, perturbed);
  double sum = 0;
  for (const ClassScore& s : e.benchmark->scores()) {
    EXPECT_DOUBLE_EQ(s.iou, script.iou.at(s.id)) << s.id;
    sum += script.iou.at(s.id);
  }
  EXPECT_DOUBLE_EQ(e.benchmark->mean_iou(), sum / 20.0);
  // By hand: chair keeps 2/3 of its vertices (TP), table gains the rest as FP.
  const ClassScore chair = e.benchmark->score(*e.benchmark->index_of(5));
  EXPECT_EQ(chair.tp + chair.fn, chairs);
  EXPECT_EQ(chair.fn, (chairs + 2) / 3);
  EXPECT_EQ(chair.fp, 0u);
  EXPECT_EQ(e.benchmark->score(*e.benchmark->index_of(7)).fp, chair.fn);
  EXPECT_LT(e.benchmark->mean_iou(), 1.0);

  // The voxel protocols against the std::map reference.
  const LabelledPoints truth{gt.mesh.positions, gt.labels};
  const LabelledPoints prediction{gt.mesh.positions, perturbed};
  for (const host::VoxelEvaluation* v : {&*e.voxels, &*e.seed000}) {
    const ReferenceVoxelScores ref = reference_voxels(truth, prediction, v->voxel_size);
    EXPECT_EQ(v->counted, ref.counted);
    EXPECT_DOUBLE_EQ(v->confusion.global_accuracy(), static_cast<double>(ref.correct) / ref.counted);
    double acc_sum = 0;
    for (const auto& [id, ct] : ref.correct_and_total) {
      const ClassScore s = v->confusion.score(*v->confusion.index_of(id));
      EXPECT_EQ(s.tp, ct.first) << id;
      EXPECT_EQ(s.gt_count, ct.second) << id;
      const uint64_t predicted = ref.predicted.count(id) ? ref.predicted.at(id) : 0;
      EXPECT_EQ(s.pred_count, predicted) << id;
      acc_sum += static_cast<double>(ct.first) / ct.second;
    }
    EXPECT_DOUBLE_EQ(v->confusion.mean_class_accuracy(), acc_sum / ref.correct_and_total.size());
    EXPECT_LT(v->confusion.global_accuracy(), 1.0);
  }
}

}  // namespace
}  // namespace semfuse::test
