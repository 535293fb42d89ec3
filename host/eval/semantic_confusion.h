#pragma once
// A confusion matrix over a list of scored classes, and the scores ScanNet's
// 3D semantic benchmark (BenchmarkScripts/3d_evaluation/
// evaluate_semantic_label.py) and the seeds' voxel protocols read from it.
//
// Rows are ground-truth classes, columns predicted classes plus one more
// column, "unknown", for every prediction that is not a scored class (0 =
// no prediction, an id outside the list). As in the benchmark script:
//
//   - a ground-truth id that is not a scored class is skipped (counted in
//     ignored(), nowhere else);
//   - TP = M[c][c]; FN = row c's sum - TP, so an unknown prediction is a
//     false negative of its ground-truth class and a false positive of none;
//   - FP = column c's sum over the other scored rows;
//   - IoU = TP / (TP + FP + FN), NaN when the denominator is 0 (the class
//     is neither in the ground truth nor predicted on a scored vertex).
//
// The script stops there (it prints per-class IoU for a whole test set,
// where every class occurs, and fails on a NaN); mean_iou() averages the
// classes whose IoU is not NaN, as numpy's nanmean would. A class predicted
// but absent from the ground truth has IoU 0 and is in the mean.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace semfuse::host {

struct ClassScore {
  uint16_t id = 0;
  uint64_t tp = 0, fp = 0, fn = 0;
  uint64_t gt_count = 0;    // row sum: scored samples of this class
  uint64_t pred_count = 0;  // column sum: scored samples predicted as it
  double iou = 0.0;         // NaN when tp + fp + fn == 0
  double accuracy = 0.0;    // tp / gt_count (recall), NaN when gt_count == 0
};

class SemanticConfusion {
 public:
  // Throws std::invalid_argument for an empty list, a repeated id or id 0
  // (0 is "no label" everywhere).
  explicit SemanticConfusion(std::vector<uint16_t> class_ids);
  // The 20 VALID_CLASS_IDS, in the benchmark's order.
  static SemanticConfusion scannet20();

  // One sample (or `count` of them) with ground truth `gt` predicted as `pred`.
  void add(uint16_t gt, uint16_t pred, uint64_t count = 1);

  const std::vector<uint16_t>& class_ids() const { return ids_; }
  size_t class_count() const { return ids_.size(); }
  size_t column_count() const { return ids_.size() + 1; }
  size_t unknown_column() const { return ids_.size(); }
  // Row or column of a label id; nullopt for one that is not scored.
  std::optional<size_t> index_of(uint16_t id) const;
  uint64_t at(size_t row, size_t column) const { return counts_[row * column_count() + column]; }
  uint64_t row_sum(size_t row) const;

  uint64_t scored() const { return scored_; }    // samples whose ground truth is a scored class
  uint64_t ignored() const { return ignored_; }  // samples skipped for their ground truth
  uint64_t correct() const;                      // trace

  ClassScore score(size_t row) const;
  std::vector<ClassScore> scores() const;

  // Mean IoU over classes whose IoU is not NaN (NaN when none is).
  double mean_iou() const;
  size_t iou_class_count() const;
  // correct / scored: every scored sample weighs the same (NaN when none).
  double global_accuracy() const;
  // Mean of per-class accuracies over classes present in the ground truth
  // (NaN when none): every class weighs the same.
  double mean_class_accuracy() const;
  // Per-class accuracies weighted by each class's share of the scored
  // samples (seed 000's "weighted" voxel accuracy). Equals global_accuracy()
  // up to rounding; computed as the seed states it.
  double weighted_class_accuracy() const;

 private:
  std::vector<uint16_t> ids_;
  std::vector<int16_t> column_of_id_;  // 65536 entries, -1 for an unscored id
  std::vector<uint64_t> counts_;       // class_count() x column_count(), row major
  uint64_t scored_ = 0, ignored_ = 0;
};

}  // namespace semfuse::host
