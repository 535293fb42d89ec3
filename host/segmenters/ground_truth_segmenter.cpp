#include "host/segmenters/ground_truth_segmenter.h"

#include "host/scan/pixel_budget.h"
#include "host/segmenters/annotations_at_depth.h"
#include "host/segmenters/file_segmenters.h"

namespace semfuse::host {

GroundTruthSegmenter::GroundTruthSegmenter(const ScanNetLabelMap& map, const ClassSet& classes)
    : classes_(static_cast<uint32_t>(classes.size())), table_(LabelClassTable::from_scannet_ids(map, classes)) {}

std::string label_image_name(const Frame& frame) {
  return "label-filt/" + std::to_string(frame.index) + ".png (frame " + std::to_string(frame.index) + ")";
}

uint64_t GroundTruthSegmenter::output_pixels(const ScanInfo& scan) const {
  return annotation_pixels_at_depth(scan);
}

ClassConfidences GroundTruthSegmenter::segment(const Frame& frame, size_t) {
  if (frame.labels.empty()) return ClassConfidences{0, 0, classes_, {}};
  const AnnotationsAtDepth at(frame);
  return one_hot(table_.classes_of(at.labels(), label_image_name(frame)), at.width(), at.height(), classes_);
}

}  // namespace semfuse::host
