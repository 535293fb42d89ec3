#pragma once
// The voxelised protocols of the seeds, which score a labelled mesh without
// caring whose vertices it has:
//
//   seed 002 (section 6.3, after RSNet): treat both meshes as point clouds,
//   voxelise each, a voxel's label the majority vote of its points; compare
//   the voxels both hold, skipping voxels that are empty on either side or
//   not annotated in the ground truth; report global accuracy, mean class
//   accuracy, per-class IoU and mIoU (default voxel 5 cm).
//
//   seed 000 (section IV-B, Table VI): voxel prediction accuracy at 4.8 cm
//   (ScanNet's voxel size), per class, averaged weighted by each class's
//   share of the voxels and unweighted.
//
// Both run on the same machinery: points are binned into voxels of a grid
// anchored at the world origin (so ground truth and prediction share cells);
// labels that are not scored classes become 0 before the vote, so "not
// annotated" (and, for predictions, "unknown") is one candidate; the vote's
// ties go to the smaller id (numpy's argmax over a bincount does the same).
// A ground-truth voxel whose majority is 0 is not annotated and skipped; a
// prediction voxel whose majority is 0 counts as an unknown prediction.
// Vertices only: faces are ignored, as seed 002 says.

#include <cstdint>
#include <span>
#include <vector>

#include "host/eval/labelled_points.h"
#include "host/eval/semantic_confusion.h"

namespace semfuse::host {

struct VoxelLabels {
  double voxel_size = 0.0;
  std::vector<uint64_t> keys;    // ascending; a packed (x, y, z) voxel coordinate
  std::vector<uint16_t> labels;  // the majority label of each voxel's points (0 = none of `scored_ids`)
  std::vector<uint32_t> points;  // how many points fell in each voxel
};

// Throws std::invalid_argument for a voxel size that is not positive and
// finite, mismatched spans, or points beyond +-2^20 voxels of the origin.
VoxelLabels voxelize_labels(std::span<const float> positions, std::span<const uint16_t> labels, double voxel_size,
                            std::span<const uint16_t> scored_ids);

struct VoxelEvaluation {
  double voxel_size = 0.0;
  SemanticConfusion confusion;      // over the counted voxels
  size_t gt_voxels = 0;             // occupied by ground-truth points
  size_t gt_unannotated = 0;        // ... whose majority is no scored class: skipped
  size_t gt_without_prediction = 0; // annotated, but no predicted point in them: skipped
  size_t predicted_voxels = 0;      // occupied by predicted points
  size_t predicted_without_gt = 0;  // ... with no ground-truth point: skipped
  size_t counted = 0;               // = confusion.scored()
};

VoxelEvaluation evaluate_voxels(const LabelledPoints& ground_truth, const LabelledPoints& prediction,
                                double voxel_size, const std::vector<uint16_t>& scored_ids);

}  // namespace semfuse::host
