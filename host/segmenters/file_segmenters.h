#pragma once
// Segmentations a user's own network wrote to disk, one file per frame:
//
//   npy:DIR         DIR/<n>.npy, class probabilities, float16/32/64,
//                   shape CxHxW or HxWxC (or 1xCxHxW, 1xHxWxC as a batch of one)
//   npy-logits:DIR  the same files holding logits; a softmax makes them probabilities
//   png:DIR         DIR/<n>.png, one class id per pixel (8- or 16-bit, one
//                   channel), the network's argmax; ids are ClassSet ids
//                   (nyu40 ids for the built-in sets), other ids and 0 carry
//                   no information
//
// <n> is the frame's number in the scan (the N of ScanNet's frame-N / N.jpg
// files); when DIR has no file of that name, the frame's position in the
// scan (0-based, in scan order) is tried, for outputs numbered by a script
// that enumerated the frames it was given. Channel c of a .npy file is
// class c of the run's ClassSet, so the file's class axis must have exactly
// that many entries. Every error names the file and what is wrong.

#include <filesystem>
#include <string>

#include "host/scan/pixel_budget.h"
#include "host/segmenters/label_classes.h"
#include "host/segmenters/npy_file.h"
#include "host/segmenters/segmenter.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

// The file of frame `frame_number` at scan position `position` in `dir`:
// <frame_number><extension>, else <position><extension>. Throws ScanError
// naming both when neither exists.
std::filesystem::path frame_file(const std::filesystem::path& dir, uint32_t frame_number, size_t position,
                                 const std::string& extension);

// Per-frame class confidences from one .npy array of `file`'s name
// (errors name it): the class axis is the first or the last axis of
// length classes; ambiguous (both) and missing (neither) are errors.
// Probabilities must lie in [0, 1]; each pixel is divided by its sum
// (float16 rounding, or a dropped "unlabelled" channel, then still give one)
// and an all-zero pixel is no information. Logits go through a softmax.
ClassConfidences confidences_from_npy(const NpyArray& array, uint32_t classes, bool logits,
                                      const std::string& file);

class NpySegmenter : public Segmenter {
 public:
  // Throws ScanError when `dir` is not a folder.
  NpySegmenter(std::filesystem::path dir, const ClassSet& classes, bool logits);
  std::string describe() const override;
  ClassConfidences segment(const Frame& frame, size_t position) override;

 private:
  std::filesystem::path dir_;
  uint32_t classes_;
  bool logits_;
};

class LabelPngSegmenter : public Segmenter {
 public:
  // Throws ScanError when `dir` is not a folder. Images over `budget` (the
  // scan's PixelBudget::for_annotations) are refused before they are
  // decoded.
  LabelPngSegmenter(std::filesystem::path dir, const ClassSet& classes, PixelBudget budget = {});
  std::string describe() const override;
  ClassConfidences segment(const Frame& frame, size_t position) override;
  uint64_t output_pixels(const ScanInfo& scan) const override;  // the pixel budget

 private:
  std::filesystem::path dir_;
  uint32_t classes_;
  LabelClassTable table_;
  PixelBudget budget_;
};

// Confidences one-hot on the class of each pixel (kNoClass: all zero).
ClassConfidences one_hot(const std::vector<int16_t>& classes_of_pixels, uint32_t width, uint32_t height,
                         uint32_t classes);

}  // namespace semfuse::host
