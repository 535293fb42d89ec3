#pragma once
// 2D scores of a segmenter's output against ground truth, accumulated over
// frames: per class true positives, false positives and false negatives of
// the argmax, IoU = TP / (TP + FP + FN), mIoU over the classes that occur.
// Scored like ScanNet's benchmark: only pixels whose true class is in the
// set count; there, a pixel without information is a false negative of its
// class. Safe to use from several threads.

#include <mutex>
#include <span>
#include <vector>

#include "host/segmenters/segmenter.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

class SegmentationScore {
 public:
  explicit SegmentationScore(const ClassSet& classes);

  // `truth`: the ClassSet position of each ground-truth pixel (kNoClass,
  // -1, where none), truth_width x truth_height; the confidences are
  // sampled at each ground-truth pixel by nearest sample when their size
  // differs.
  void add(const ClassConfidences& predicted, std::span<const int16_t> truth, uint32_t truth_width,
           uint32_t truth_height);
  // The same for predictions given as ClassSet positions (kNoClass: no
  // information), one per ground-truth pixel.
  void add_labels(std::span<const int16_t> predicted, std::span<const int16_t> truth);
  SegmentationStats stats() const;

 private:
  // Adds one frame's counts.
  void merge(const std::vector<uint64_t>& tp, const std::vector<uint64_t>& fp, const std::vector<uint64_t>& fn,
             uint64_t pixels, uint64_t correct);

  mutable std::mutex mutex_;
  std::vector<ClassScore> classes_;
  size_t frames_ = 0;
  uint64_t pixels_ = 0, correct_ = 0;
};

}  // namespace semfuse::host
