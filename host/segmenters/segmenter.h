#pragma once
// Per-frame 2D semantic input: what a segmenter hands the fusion for one
// frame, and the interface every source of it (a user's network output on
// disk, ground-truth labels, the simulated segmenter, an ONNX network run by
// the sidecar) implements. The confidences are at whatever resolution the source produces
// (a network's: the colour image's); confidences_at_depth maps them to the
// depth image's pixels, which is what the fusion integrates.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "host/scan/scan_source.h"
#include "host/segmenters/instances.h"

namespace semfuse::host {

// Class confidences of one frame, pixel-major:
// values[(v * width + u) * classes + c], c an index into the run's ClassSet.
// Each pixel's vector sums to 1, or is all zero: no information (the pixel
// is unannotated, or its class is outside the set). A frame with no
// information at all may be empty (width = height = 0, values empty).
struct ClassConfidences {
  uint32_t width = 0, height = 0, classes = 0;
  std::vector<float> values;

  bool empty() const { return width == 0 || height == 0; }
  size_t pixel_count() const { return static_cast<size_t>(width) * height; }
  const float* pixel(uint32_t u, uint32_t v) const {
    return values.data() + (static_cast<size_t>(v) * width + u) * classes;
  }
  float* pixel(uint32_t u, uint32_t v) { return values.data() + (static_cast<size_t>(v) * width + u) * classes; }
  // An all-zero (no information) image of the given size.
  static ClassConfidences zeros(uint32_t width, uint32_t height, uint32_t classes);
};

// The index of the largest confidence of pixel `p` (pixel-major index), or
// nothing for a pixel without information. Ties go to the lower index.
inline std::optional<uint32_t> argmax_class(const ClassConfidences& confidences, size_t p) {
  const float* v = confidences.values.data() + p * confidences.classes;
  uint32_t best = 0;
  for (uint32_t c = 1; c < confidences.classes; ++c) {
    if (v[c] > v[best]) best = c;
  }
  if (confidences.classes == 0 || !(v[best] > 0.0f)) return std::nullopt;
  return best;
}

// Per-class 2D scores of a segmenter's output against the frames' ground
// truth, accumulated over the frames it produced (segmentation_score.h).
struct ClassScore {
  uint16_t id = 0;  // the ClassSet id (nyu40 for the built-in sets)
  std::string name;
  uint64_t true_positives = 0, false_positives = 0, false_negatives = 0;
  // TP / (TP + FP + FN); nothing when the class was neither in the ground
  // truth nor predicted (it then does not count towards the mean).
  std::optional<double> iou;
};
struct SegmentationStats {
  size_t frames = 0;          // frames scored (those with ground truth)
  uint64_t pixels = 0;        // ground-truth pixels of a class in the set
  uint64_t correct = 0;       // ... whose argmax was that class
  std::vector<ClassScore> classes;  // in ClassSet order
  double mean_iou = 0.0;      // over classes with an IoU; 0 when none has one
  double pixel_accuracy() const { return pixels ? static_cast<double>(correct) / pixels : 0.0; }
};

// What a segmenter measured and found for the frame segment() last
// returned, besides its confidences.
struct SegmentDetails {
  // Named parts of segment()'s time in ms, e.g. {"inference", 12.1}, {"ipc", 0.9}.
  std::vector<std::pair<std::string, double>> timings_ms;
  // An instance segmenter's detections (host/segmenters/instances.h).
  std::optional<FrameInstances> instances;
};

class Segmenter {
 public:
  virtual ~Segmenter() = default;
  // One line for reports and logs, e.g. "simulated (seed 1)".
  virtual std::string describe() const = 0;
  // The confidences of `frame`, the scan's frame at `position` (0-based in
  // the scan, as ScanSource::read_frame takes it). Called by one thread at a
  // time, in frame order. Throws ScanError naming the file and frame.
  virtual ClassConfidences segment(const Frame& frame, size_t position) = 0;
  // Which of the scan's 2-D annotations segment() reads from its frames
  // (ScanSource::set_read_annotations): a network's output needs neither.
  struct Annotations {
    bool labels = false, instances = false;
  };
  virtual Annotations annotations_read() const { return {}; }
  // The most pixels segment()'s confidences have for a frame of `scan`,
  // which the memory budget counts them at (docs/design.md, "Memory
  // budget"): by default the larger of the colour and depth images (a
  // network run on the colour image); sources made from annotation images
  // their pixel budget (host/scan/pixel_budget.h).
  virtual uint64_t output_pixels(const ScanInfo& scan) const;
  // The source's own 2D scores against ground truth, where it keeps them
  // (the simulated segmenter does). Safe to call while segment() runs.
  virtual std::optional<SegmentationStats> stats() const { return std::nullopt; }
  // Hands over (and forgets) the details of the frame segment() last
  // returned; called on segment()'s thread right after it. Most sources
  // have none.
  virtual SegmentDetails take_details() { return {}; }
};

// The confidences at the depth image's pixels: each depth pixel takes the
// confidence pixel nearest to the same relative position (pixel centres
// scaled from the depth image's size to the confidence image's).
//
// This assumes the two images share one field of view, as ScanNet's
// registered colour and depth streams do (1296x968 colour and 640x480 depth
// see the same view to within a few pixels): a network run on the colour
// image then labels what the depth pixel at the same relative position sees.
// An empty input gives an all-zero (no information) depth-sized image.
ClassConfidences confidences_at_depth(const ClassConfidences& confidences, uint32_t depth_width,
                                      uint32_t depth_height);
// The same, handing the input's buffer on when it already has the depth
// image's size (a full-resolution copy is tens of megabytes).
ClassConfidences confidences_at_depth(ClassConfidences&& confidences, uint32_t depth_width, uint32_t depth_height);

// The nearest-sample map behind it, along one axis: for each of `to_size`
// pixels, the pixel of a `from_size`-pixel axis whose centre is nearest to
// the same relative position, floor((i + 0.5) * from_size / to_size).
std::vector<uint32_t> nearest_samples(uint32_t to_size, uint32_t from_size);

}  // namespace semfuse::host
