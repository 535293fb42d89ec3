#pragma once
// A frame's 2D annotations (label-filt / instance-filt) at the resolution
// the segmenters made from them work at. ScanNet's are at the colour
// image's 1296x968, four times the depth image's pixels, while fusion takes
// one confidence vector per depth pixel: one-hot or simulated confidences
// for 20 classes at colour size would be 100 MB a frame, made only to be
// sampled down. So annotations finer than depth are taken at the depth
// image's pixels first, each depth pixel the annotation pixel nearest to
// the same relative position (nearest_samples, the map confidences_at_depth
// applies): a source's confidences at depth are then what they would have
// been had it worked at the annotations' size and been mapped to depth.
// Annotations as coarse as depth or coarser are used as they are.

#include <cstdint>
#include <span>
#include <vector>

#include "host/scan/scan_source.h"

namespace semfuse::host {

// The most pixels an AnnotationsAtDepth of `scan`'s frames has: the
// annotations' pixel budget (pixel_budget.h), at most the depth image's.
uint64_t annotation_pixels_at_depth(const ScanInfo& scan);

class AnnotationsAtDepth {
 public:
  // Views `frame`'s own images (which must outlive this) or resampled
  // copies of them.
  explicit AnnotationsAtDepth(const Frame& frame);

  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  // Empty where the frame has none.
  std::span<const uint16_t> labels() const { return labels_; }
  std::span<const uint16_t> instances() const { return instances_; }

 private:
  uint32_t width_ = 0, height_ = 0;
  std::span<const uint16_t> labels_, instances_;
  std::vector<uint16_t> own_labels_, own_instances_;
};

}  // namespace semfuse::host
