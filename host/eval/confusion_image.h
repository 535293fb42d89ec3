#pragma once
// A confusion matrix as a picture: rows are ground-truth classes, columns the
// predicted classes plus "unknown" (no prediction, or none of the scored
// classes), each row normalised to the fraction of its samples, so a perfect
// prediction is a dark diagonal. Cells show the percentage; rows without
// ground truth are grey; each row's sample count is at its right. Drawn
// with OpenCV, class names on both axes (column names read bottom to top).

#include <filesystem>
#include <span>
#include <string>

#include <opencv2/core.hpp>

#include "host/eval/semantic_confusion.h"

namespace semfuse::host {

// One name per scored class, in the confusion's order. Returns a BGR image.
// Throws std::invalid_argument when the names do not match the classes.
cv::Mat draw_confusion_matrix(const SemanticConfusion& confusion, std::span<const std::string> class_names,
                              const std::string& title);

// Draws and writes a PNG atomically.
void write_confusion_png(const std::filesystem::path& path, const SemanticConfusion& confusion,
                         std::span<const std::string> class_names, const std::string& title);

// Where draw_confusion_matrix puts cell (row, column), for callers (and tests)
// that look at the picture: the cell's top-left pixel and its edge.
struct ConfusionLayout {
  int left = 0, top = 0;  // of cell (0, 0)
  int cell = 0;
};
ConfusionLayout confusion_layout(const SemanticConfusion& confusion, std::span<const std::string> class_names,
                                 const std::string& title);

}  // namespace semfuse::host
