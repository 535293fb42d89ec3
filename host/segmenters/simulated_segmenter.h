#pragma once
// `--semantics simulated[:SEED[:CONFUSION_FILE]]`: a 2D segmenter simulated
// from each frame's ground-truth label image, wrong in the ways real indoor
// networks are, so fusion can be measured without a network:
//
//   1. object confusions: each object (instance, else class) is taken for a
//      class drawn from its row of the confusion matrix; the choice holds
//      for a few frames at a time, as a network's verdict on an object
//      persists over neighbouring views, and may cover only part of it;
//   2. bleeding: near the edge of a nearer surface (a depth step), the
//      nearer surface's label spills a few pixels onto what lies behind;
//   3. depth-dependent errors: cells of the image are mislabelled with a
//      rate that is low at mid range and grows very near and far
//      (error_rate()), which is what the fusion's depth weight W^D learns;
//   4. blobs: a few random regions per frame relabelled as a whole;
//   5. soft outputs: each pixel's vector peaks on the predicted class (less
//      so near, far and where it is wrong), the rest going to the true class
//      and the predicted class's look-alikes, a little to every class.
//
// Everything is a hash of (seed, frame number, ...), so a frame's output
// depends only on the seed and the frame, not on which frames ran before or
// on which thread. The segmenter scores its own argmax against the ground
// truth of the frames it produced (stats()).
//
// Output is at the label images' resolution, or the depth image's where
// that is coarser (annotations_at_depth.h). Pixels that are unannotated,
// or whose class is outside the set, carry no information; so does a frame
// without a label image (and it is not scored).

#include <cstdint>
#include <filesystem>
#include <string>

#include "host/segmenters/confusion_matrix.h"
#include "host/segmenters/label_classes.h"
#include "host/segmenters/segmentation_score.h"
#include "host/segmenters/segmenter.h"

namespace semfuse::host {

struct SimulatedSegmenterOptions {
  uint64_t seed = 1;
  std::filesystem::path confusion_file;  // empty: the built-in matrix
  // Pixel sizes are given for a 640-pixel-wide image and scale with width.
  double object_error_scale = 1.0;  // scales each class's 1 - diagonal
  uint32_t object_hold_frames = 10;  // how long an object-level verdict holds
  double bleed_pixels = 3.0;
  double bleed_share = 0.7;          // share of edge cells where labels bleed
  double edge_step = 0.10;           // metres (plus 5% of the depth) that make a depth edge
  double cell_pixels = 20.0;
  // Error rate of a cell by depth: near_error up to near_full, falling to
  // mid_error at near_depth, mid_error up to far_depth, rising to far_error
  // at far_full and beyond. Pixels without depth get mid_error.
  double near_error = 0.45, mid_error = 0.05, far_error = 0.40;
  double near_full = 0.4, near_depth = 1.0, far_depth = 3.0, far_full = 5.0;
  double blobs_per_frame = 2.0;      // mean (Poisson)
  double blob_radius = 0.08;         // mean, as a share of the image width
  // The predicted class's confidence lies in [peak_min, peak_max];
  // peak_min above 0.5 keeps the argmax on the predicted class.
  double peak_min = 0.55, peak_max = 0.95;
};

class SimulatedSegmenter : public Segmenter {
 public:
  // Throws ScanError for an unreadable confusion file, std::invalid_argument
  // for options out of range.
  SimulatedSegmenter(const ScanNetLabelMap& map, const ClassSet& classes, SimulatedSegmenterOptions options = {});
  std::string describe() const override;
  ClassConfidences segment(const Frame& frame, size_t position) override;
  // The labels as the truth it corrupts and scores against, the instances
  // for its per-object errors.
  Annotations annotations_read() const override { return {.labels = true, .instances = true}; }
  uint64_t output_pixels(const ScanInfo& scan) const override;  // annotation_pixels_at_depth
  std::optional<SegmentationStats> stats() const override { return score_.stats(); }

  // The chance that a cell at `depth_m` metres is mislabelled (0: no depth).
  double error_rate(double depth_m) const;
  const SimulatedSegmenterOptions& options() const { return options_; }

 private:
  SimulatedSegmenterOptions options_;
  uint32_t classes_;
  LabelClassTable table_;
  ConfusionMatrix confusion_;
  std::vector<float> mistake_rows_;  // confusion_.mistake_probability, row-major, as floats
  SegmentationScore score_;
};

}  // namespace semfuse::host
