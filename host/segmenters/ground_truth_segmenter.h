#pragma once
// `--semantics labels`: each frame's own 2D ground truth (ScanNet's
// label-filt image), one-hot, at the label images' resolution or the depth
// image's where that is coarser (annotations_at_depth.h): the upper
// bound of what any 2D network could feed the fusion. Label ids go through
// the scan's label map to nyu40 ids, then to the run's ClassSet; pixels that
// are unannotated or of a class outside the set carry no information, and so
// does a frame without a label image.

#include "host/segmenters/label_classes.h"
#include "host/segmenters/segmenter.h"

namespace semfuse::host {

class GroundTruthSegmenter : public Segmenter {
 public:
  GroundTruthSegmenter(const ScanNetLabelMap& map, const ClassSet& classes);
  std::string describe() const override { return "labels (2D ground truth, one-hot)"; }
  ClassConfidences segment(const Frame& frame, size_t position) override;
  Annotations annotations_read() const override { return {.labels = true, .instances = false}; }
  uint64_t output_pixels(const ScanInfo& scan) const override;  // annotation_pixels_at_depth

 private:
  uint32_t classes_;
  LabelClassTable table_;
};

// The name a frame's label image goes by in errors.
std::string label_image_name(const Frame& frame);

}  // namespace semfuse::host
