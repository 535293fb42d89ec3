#include "host/segmenters/segmentation_score.h"

#include <stdexcept>

namespace semfuse::host {

SegmentationScore::SegmentationScore(const ClassSet& classes) {
  for (const ClassInfo& c : classes.classes()) {
    ClassScore s;
    s.id = c.id;
    s.name = c.name;
    classes_.push_back(s);
  }
}

void SegmentationScore::add(const ClassConfidences& predicted, std::span<const int16_t> truth, uint32_t truth_width,
                            uint32_t truth_height) {
  if (truth.size() != static_cast<size_t>(truth_width) * truth_height) {
    throw std::invalid_argument("SegmentationScore: the ground truth is not truth_width x truth_height");
  }
  // Resample only when the sizes differ: a full-resolution copy is large.
  ClassConfidences resampled;
  const bool same_size = predicted.width == truth_width && predicted.height == truth_height;
  if (!same_size) resampled = confidences_at_depth(predicted, truth_width, truth_height);
  const ClassConfidences& at_truth = same_size ? predicted : resampled;
  const size_t n = classes_.size();
  std::vector<uint64_t> tp(n, 0), fp(n, 0), fn(n, 0);
  uint64_t pixels = 0, correct = 0;
  for (size_t p = 0; p < truth.size(); ++p) {
    if (truth[p] < 0) continue;  // not scored, whatever was predicted
    const size_t t = static_cast<size_t>(truth[p]);
    ++pixels;
    const std::optional<uint32_t> guess = at_truth.classes == n ? argmax_class(at_truth, p) : std::nullopt;
    if (guess && *guess == t) {
      ++tp[t];
      ++correct;
    } else {
      ++fn[t];
      if (guess) ++fp[*guess];
    }
  }
  merge(tp, fp, fn, pixels, correct);
}

void SegmentationScore::add_labels(std::span<const int16_t> predicted, std::span<const int16_t> truth) {
  if (predicted.size() != truth.size()) throw std::invalid_argument("SegmentationScore: sizes differ");
  const size_t n = classes_.size();
  std::vector<uint64_t> tp(n, 0), fp(n, 0), fn(n, 0);
  uint64_t pixels = 0, correct = 0;
  for (size_t p = 0; p < truth.size(); ++p) {
    if (truth[p] < 0) continue;
    const size_t t = static_cast<size_t>(truth[p]);
    ++pixels;
    if (predicted[p] == truth[p]) {
      ++tp[t];
      ++correct;
    } else {
      ++fn[t];
      if (predicted[p] >= 0 && static_cast<size_t>(predicted[p]) < n) ++fp[static_cast<size_t>(predicted[p])];
    }
  }
  merge(tp, fp, fn, pixels, correct);
}

void SegmentationScore::merge(const std::vector<uint64_t>& tp, const std::vector<uint64_t>& fp,
                              const std::vector<uint64_t>& fn, uint64_t pixels, uint64_t correct) {
  const size_t n = classes_.size();
  std::lock_guard<std::mutex> lock(mutex_);
  ++frames_;
  pixels_ += pixels;
  correct_ += correct;
  for (size_t c = 0; c < n; ++c) {
    classes_[c].true_positives += tp[c];
    classes_[c].false_positives += fp[c];
    classes_[c].false_negatives += fn[c];
  }
}

SegmentationStats SegmentationScore::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  SegmentationStats s;
  s.frames = frames_;
  s.pixels = pixels_;
  s.correct = correct_;
  s.classes = classes_;
  double sum = 0;
  size_t counted = 0;
  for (ClassScore& c : s.classes) {
    const uint64_t denominator = c.true_positives + c.false_positives + c.false_negatives;
    if (denominator == 0) continue;
    c.iou = static_cast<double>(c.true_positives) / static_cast<double>(denominator);
    sum += *c.iou;
    ++counted;
  }
  s.mean_iou = counted ? sum / static_cast<double>(counted) : 0.0;
  return s;
}

}  // namespace semfuse::host
