#pragma once
// `--semantics simulated[:SEED[:CONFUSION_FILE]]`: a 2D segmenter simulated
// from each frame's ground-truth labels whose errors belong to the object
// and the 3D region, not to the frame, as a trained network's do. A
// network that takes a desk for a cabinet does so from most views; views
// then do not outvote it, and fusion gains a few points over 2D rather
// than tens (simulated-independent, simulated_segmenter.h, errs afresh in
// every frame and is outvoted). Its errors:
//
//   1. object verdicts: each object (instance, else class), or each part of
//      it within a 2 m chunk of space (a stretch of wall), is taken for a
//      class drawn from its row of the confusion matrix. Part of that error
//      is systematic (the object is wrong from every direction); the rest
//      is drawn per viewing bin: the direction and distance from the
//      object's centre to the camera, in coarse bins whose edges each
//      object places at its own offset. A wrong verdict covers the whole
//      object or a part of it made of 3D cells, the same part in every
//      view; objects seen near or far are wrong more often.
//   2. geometric bleeding: within a few pixels of a depth step the nearer
//      surface's label spills onto the farther one; across a crease (a
//      normal discontinuity, e.g. where a cabinet meets the floor) the
//      label of one of the two objects, the same one in every view,
//      spills onto the other.
//   3. regional errors by depth: 3D cells of the scene are mislabelled
//      from a viewing bin with a rate that grows very near and far
//      (error_rate()).
//   4. soft outputs: the argmax is the prediction, its confidence lower
//      near, far and where it is wrong, the rest going to the true class
//      and the prediction's look-alikes.
//
// The built-in confusion matrix is rdfnet_lite's (tools/models), measured
// by semfuse-segmenter-score on a synth scan it did not train on (seed
// 201): desk taken for cabinet, picture for wall, toilet for bathtub and
// counter, and so on; classes it has no row for keep the simulated
// segmenter's built-in rows. Everything is a hash of (seed, object, cell,
// viewing bin, ...), never of the frame number or of earlier frames, so
// the output depends on the seed and the frame's content and pose only.
//
// Output is at the depth image's resolution (the label images sampled to
// it by nearest sample), which is what the fusion integrates; the source
// scores its argmax against the labels so sampled (stats()).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "host/segmenters/confusion_matrix.h"
#include "host/segmenters/label_classes.h"
#include "host/segmenters/segmentation_score.h"
#include "host/segmenters/segmenter.h"

namespace semfuse::host {

struct SimulatedNetworkOptions {
  uint64_t seed = 1;
  std::filesystem::path confusion_file;  // empty: the built-in (rdfnet_lite's) matrix
  // Object verdicts.
  double object_error_scale = 1.5;   // scales each class's 1 - diagonal
  double systematic_share = 0.45;    // share of that error that holds from every direction
  double direction_bin_degrees = 40; // width of the azimuth and elevation bins
  double distance_bin_ratio = 2.0;   // the distance bins' far / near edge
  double partial_share = 0.3;        // share of wrong verdicts that cover only part of the object
  double chunk_size = 2.0;           // metres: an object's parts within chunks this size have verdicts of their own
  double object_near_error = 0.25, object_far_error = 0.25;  // added at near_full and far_full
  // 3D cells (metres) of regional errors, bleeding decisions and partial verdicts.
  double cell_size = 0.35;
  // Regional error rate by depth, as in simulated-independent: near_error
  // up to near_full, falling to mid_error at near_depth, mid_error up to
  // far_depth, rising to far_error at far_full and beyond.
  double near_error = 0.35, mid_error = 0.03, far_error = 0.30;
  double near_full = 0.4, near_depth = 1.0, far_depth = 3.0, far_full = 5.0;
  // Bleeding; pixel sizes are for a 640-pixel-wide image and scale with width.
  double bleed_pixels = 3.0;
  double bleed_share = 0.7;       // share of (cell, viewing bin) pairs where labels bleed
  double edge_step = 0.10;        // metres (plus 5% of the depth) that make a depth edge
  double crease_degrees = 40.0;   // normal change that makes a crease
  // The predicted class's confidence lies in [peak_min, peak_max].
  double peak_min = 0.55, peak_max = 0.95;
};

class SimulatedNetworkSegmenter : public Segmenter {
 public:
  // Throws ScanError for an unreadable confusion file, std::invalid_argument
  // for options out of range.
  SimulatedNetworkSegmenter(const ScanNetLabelMap& map, const ClassSet& classes, SimulatedNetworkOptions options = {});
  std::string describe() const override;
  ClassConfidences segment(const Frame& frame, size_t position) override;
  Annotations annotations_read() const override { return {.labels = true, .instances = true}; }
  uint64_t output_pixels(const ScanInfo& scan) const override;  // the depth image's pixels
  std::optional<SegmentationStats> stats() const override { return score_.stats(); }

  // The chance that a cell at `depth_m` metres is mislabelled (0: no depth).
  double error_rate(double depth_m) const;
  const SimulatedNetworkOptions& options() const { return options_; }
  const ConfusionMatrix& confusion() const { return confusion_; }
  // rdfnet_lite's confusions over `classes` (see above).
  static ConfusionMatrix built_in_confusion(const ClassSet& classes);

 private:
  // 0 at mid range, rising to 1 at near_full and below, far_full and beyond.
  double near_shape(double depth_m) const;
  double far_shape(double depth_m) const;

  SimulatedNetworkOptions options_;
  uint32_t classes_;
  LabelClassTable table_;
  ConfusionMatrix confusion_;
  std::vector<float> mistake_rows_;  // confusion_.mistake_probability, row-major
  SegmentationScore score_;
};

}  // namespace semfuse::host
