#include "host/segmenters/segmenter.h"

#include <algorithm>
#include <cstring>
#include <utility>

namespace semfuse::host {

ClassConfidences ClassConfidences::zeros(uint32_t width, uint32_t height, uint32_t classes) {
  ClassConfidences c;
  c.width = width;
  c.height = height;
  c.classes = classes;
  c.values.assign(static_cast<size_t>(width) * height * classes, 0.0f);
  return c;
}

uint64_t Segmenter::output_pixels(const ScanInfo& scan) const {
  return std::max(uint64_t(scan.color_width) * scan.color_height, uint64_t(scan.depth_width) * scan.depth_height);
}

// In integers, so the same sizes always give the same map.
std::vector<uint32_t> nearest_samples(uint32_t to, uint32_t from) {
  std::vector<uint32_t> map(to);
  for (uint32_t i = 0; i < to; ++i) {
    const uint64_t s = (2 * static_cast<uint64_t>(i) + 1) * from / (2 * static_cast<uint64_t>(to));
    map[i] = static_cast<uint32_t>(std::min<uint64_t>(s, from - 1));
  }
  return map;
}

ClassConfidences confidences_at_depth(const ClassConfidences& confidences, uint32_t depth_width,
                                      uint32_t depth_height) {
  if (confidences.empty()) return ClassConfidences::zeros(depth_width, depth_height, confidences.classes);
  if (confidences.width == depth_width && confidences.height == depth_height) return confidences;
  ClassConfidences out = ClassConfidences::zeros(depth_width, depth_height, confidences.classes);
  const std::vector<uint32_t> cols = nearest_samples(depth_width, confidences.width);
  const std::vector<uint32_t> rows = nearest_samples(depth_height, confidences.height);
  const size_t bytes = sizeof(float) * confidences.classes;
  for (uint32_t v = 0; v < depth_height; ++v) {
    for (uint32_t u = 0; u < depth_width; ++u) {
      std::memcpy(out.pixel(u, v), confidences.pixel(cols[u], rows[v]), bytes);
    }
  }
  return out;
}

ClassConfidences confidences_at_depth(ClassConfidences&& confidences, uint32_t depth_width, uint32_t depth_height) {
  if (!confidences.empty() && confidences.width == depth_width && confidences.height == depth_height) {
    return std::move(confidences);
  }
  return confidences_at_depth(static_cast<const ClassConfidences&>(confidences), depth_width, depth_height);
}

}  // namespace semfuse::host
