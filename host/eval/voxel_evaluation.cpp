#include "host/eval/voxel_evaluation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace semfuse::host {

namespace {

constexpr int64_t kHalfRange = int64_t{1} << 20;  // 21 bits per axis

uint64_t pack(const int64_t c[3]) {
  uint64_t key = 0;
  for (int a = 2; a >= 0; --a) key = (key << 21) | static_cast<uint64_t>(c[a] + kHalfRange);
  return key;
}

}  // namespace

VoxelLabels voxelize_labels(std::span<const float> positions, std::span<const uint16_t> labels, double voxel_size,
                            std::span<const uint16_t> scored_ids) {
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size)) {
    throw std::invalid_argument("voxel size must be positive and finite, not " + std::to_string(voxel_size));
  }
  if (positions.size() != 3 * labels.size()) {
    throw std::invalid_argument("voxelize_labels: " + std::to_string(positions.size() / 3) + " points but " +
                                std::to_string(labels.size()) + " labels");
  }
  std::vector<bool> scored(65536, false);
  for (uint16_t id : scored_ids) scored[id] = true;

  std::vector<std::pair<uint64_t, uint16_t>> keyed(labels.size());
  for (size_t i = 0; i < labels.size(); ++i) {
    int64_t c[3];
    for (int a = 0; a < 3; ++a) {
      const double v = std::floor(static_cast<double>(positions[3 * i + a]) / voxel_size);
      if (!(v >= -static_cast<double>(kHalfRange) && v < static_cast<double>(kHalfRange))) {
        throw std::invalid_argument("point " + std::to_string(i) + " lies more than 2^20 voxels from the origin");
      }
      c[a] = static_cast<int64_t>(v);
    }
    keyed[i] = {pack(c), scored[labels[i]] ? labels[i] : uint16_t{0}};
  }
  std::sort(keyed.begin(), keyed.end());

  VoxelLabels out;
  out.voxel_size = voxel_size;
  for (size_t begin = 0; begin < keyed.size();) {
    size_t end = begin;
    uint16_t best_label = 0;
    size_t best_votes = 0;
    // Labels are ascending within a voxel: runs are votes, and a strict
    // comparison keeps the smaller label on a tie.
    while (end < keyed.size() && keyed[end].first == keyed[begin].first) {
      size_t run = end;
      while (run < keyed.size() && keyed[run] == keyed[end]) ++run;
      if (run - end > best_votes) {
        best_votes = run - end;
        best_label = keyed[end].second;
      }
      end = run;
    }
    out.keys.push_back(keyed[begin].first);
    out.labels.push_back(best_label);
    out.points.push_back(static_cast<uint32_t>(end - begin));
    begin = end;
  }
  return out;
}

VoxelEvaluation evaluate_voxels(const LabelledPoints& ground_truth, const LabelledPoints& prediction,
                                double voxel_size, const std::vector<uint16_t>& scored_ids) {
  const VoxelLabels gt = voxelize_labels(ground_truth.positions, ground_truth.labels, voxel_size, scored_ids);
  const VoxelLabels pred = voxelize_labels(prediction.positions, prediction.labels, voxel_size, scored_ids);
  VoxelEvaluation out{voxel_size, SemanticConfusion(scored_ids)};
  out.gt_voxels = gt.keys.size();
  out.predicted_voxels = pred.keys.size();
  // Both key lists are ascending: one merge pairs the voxels they share.
  size_t p = 0;
  size_t shared = 0;
  for (size_t g = 0; g < gt.keys.size(); ++g) {
    while (p < pred.keys.size() && pred.keys[p] < gt.keys[g]) ++p;
    const bool has_prediction = p < pred.keys.size() && pred.keys[p] == gt.keys[g];
    shared += has_prediction;
    if (gt.labels[g] == 0) {
      ++out.gt_unannotated;
    } else if (!has_prediction) {
      ++out.gt_without_prediction;
    } else {
      out.confusion.add(gt.labels[g], pred.labels[p]);
    }
  }
  out.predicted_without_gt = pred.keys.size() - shared;
  out.counted = out.confusion.scored();
  return out;
}

}  // namespace semfuse::host
