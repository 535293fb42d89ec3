#include "host/segmenters/annotations_at_depth.h"

#include <algorithm>

#include "host/scan/pixel_budget.h"
#include "host/segmenters/segmenter.h"

namespace semfuse::host {
namespace {

std::vector<uint16_t> sampled(const std::vector<uint16_t>& image, uint32_t width, const std::vector<uint32_t>& cols,
                              const std::vector<uint32_t>& rows) {
  std::vector<uint16_t> out(cols.size() * rows.size());
  uint16_t* dst = out.data();
  for (const uint32_t r : rows) {
    const uint16_t* row = image.data() + static_cast<size_t>(r) * width;
    for (const uint32_t c : cols) *dst++ = row[c];
  }
  return out;
}

}  // namespace

uint64_t annotation_pixels_at_depth(const ScanInfo& scan) {
  const uint64_t budget = PixelBudget::for_annotations(scan).pixels();
  const uint64_t depth = uint64_t(scan.depth_width) * scan.depth_height;
  return depth > 0 ? std::min(budget, depth) : budget;
}

AnnotationsAtDepth::AnnotationsAtDepth(const Frame& frame)
    : width_(frame.label_width), height_(frame.label_height), labels_(frame.labels), instances_(frame.instances) {
  const uint64_t annotation_pixels = uint64_t(frame.label_width) * frame.label_height;
  const uint64_t depth_pixels = uint64_t(frame.width) * frame.height;
  if (annotation_pixels <= depth_pixels || depth_pixels == 0) return;
  const std::vector<uint32_t> cols = nearest_samples(frame.width, frame.label_width);
  const std::vector<uint32_t> rows = nearest_samples(frame.height, frame.label_height);
  if (!frame.labels.empty()) {
    own_labels_ = sampled(frame.labels, frame.label_width, cols, rows);
    labels_ = own_labels_;
  }
  if (!frame.instances.empty()) {
    own_instances_ = sampled(frame.instances, frame.label_width, cols, rows);
    instances_ = own_instances_;
  }
  width_ = frame.width;
  height_ = frame.height;
}

}  // namespace semfuse::host
