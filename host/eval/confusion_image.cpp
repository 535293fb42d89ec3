#include "host/eval/confusion_image.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "host/runtime/atomic_file.h"

namespace semfuse::host {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kLabelScale = 0.42;
constexpr double kCellScale = 0.34;
constexpr double kTitleScale = 0.5;
constexpr int kCell = 30;
constexpr int kPad = 8;
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kEmptyRow(215, 215, 215);
// The colour of a full cell (BGR): a dark blue, readable with white text.
const cv::Vec3d kFull(120, 45, 10);

int text_width(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline).width;
}

std::vector<std::string> column_names(std::span<const std::string> class_names) {
  std::vector<std::string> names(class_names.begin(), class_names.end());
  names.push_back("unknown");
  return names;
}

struct Geometry {
  ConfusionLayout layout;
  int width = 0, height = 0;
  int column_label_height = 0;
  int count_width = 0;
};

Geometry geometry(const SemanticConfusion& confusion, std::span<const std::string> class_names,
                  const std::string& title) {
  if (class_names.size() != confusion.class_count()) {
    throw std::invalid_argument("confusion image: " + std::to_string(class_names.size()) + " names for " +
                                std::to_string(confusion.class_count()) + " classes");
  }
  Geometry g;
  int row_label = 0;
  for (const std::string& n : class_names) row_label = std::max(row_label, text_width(n, kLabelScale));
  int column_label = 0;
  for (const std::string& n : column_names(class_names)) column_label = std::max(column_label, text_width(n, kLabelScale));
  uint64_t most = 0;
  for (size_t r = 0; r < confusion.class_count(); ++r) most = std::max(most, confusion.row_sum(r));
  g.count_width = text_width("n=" + std::to_string(most), kLabelScale) + 2 * kPad;
  g.column_label_height = column_label + 2 * kPad;
  g.layout.cell = kCell;
  g.layout.left = kPad + row_label + kPad;
  g.layout.top = 2 * kPad + 16 + g.column_label_height;
  const int matrix_w = kCell * static_cast<int>(confusion.column_count());
  const int matrix_h = kCell * static_cast<int>(confusion.class_count());
  g.width = std::max(g.layout.left + matrix_w + g.count_width, 2 * kPad + text_width(title, kTitleScale));
  g.height = g.layout.top + matrix_h + kPad;
  return g;
}

}  // namespace

ConfusionLayout confusion_layout(const SemanticConfusion& confusion, std::span<const std::string> class_names,
                                 const std::string& title) {
  return geometry(confusion, class_names, title).layout;
}

cv::Mat draw_confusion_matrix(const SemanticConfusion& confusion, std::span<const std::string> class_names,
                              const std::string& title) {
  const Geometry g = geometry(confusion, class_names, title);
  const int cell = g.layout.cell, left = g.layout.left, top = g.layout.top;
  const int rows = static_cast<int>(confusion.class_count()), columns = static_cast<int>(confusion.column_count());
  cv::Mat image(g.height, g.width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(image, title, {kPad, kPad + 14}, kFont, kTitleScale, kInk, 1, cv::LINE_AA);

  for (int r = 0; r < rows; ++r) {
    const std::string& name = class_names[r];
    const int y = top + r * cell;
    cv::putText(image, name, {left - kPad - text_width(name, kLabelScale), y + cell / 2 + 5}, kFont, kLabelScale,
                kInk, 1, cv::LINE_AA);
    const uint64_t total = confusion.row_sum(r);
    cv::putText(image, "n=" + std::to_string(total), {left + columns * cell + kPad, y + cell / 2 + 5}, kFont,
                kLabelScale, kInk, 1, cv::LINE_AA);
    for (int c = 0; c < columns; ++c) {
      const cv::Rect box(left + c * cell, y, cell, cell);
      if (total == 0) {
        cv::rectangle(image, box, kEmptyRow, cv::FILLED);
        continue;
      }
      const double f = static_cast<double>(confusion.at(r, c)) / static_cast<double>(total);
      cv::Scalar colour;
      for (int k = 0; k < 3; ++k) colour[k] = 255.0 - f * (255.0 - kFull[k]);
      cv::rectangle(image, box, colour, cv::FILLED);
      const int percent = static_cast<int>(std::lround(100.0 * f));
      if (confusion.at(r, c) == 0) continue;
      const std::string text = percent == 0 ? "<1" : std::to_string(percent);
      const cv::Scalar ink = f > 0.45 ? cv::Scalar(255, 255, 255) : kInk;
      cv::putText(image, text, {box.x + (cell - text_width(text, kCellScale)) / 2, y + cell / 2 + 4}, kFont,
                  kCellScale, ink, 1, cv::LINE_AA);
    }
  }
  // Grid lines, and the diagonal framed so the eye finds it.
  for (int r = 0; r <= rows; ++r) {
    cv::line(image, {left, top + r * cell}, {left + columns * cell, top + r * cell}, cv::Scalar(190, 190, 190));
  }
  for (int c = 0; c <= columns; ++c) {
    cv::line(image, {left + c * cell, top}, {left + c * cell, top + rows * cell}, cv::Scalar(190, 190, 190));
  }
  for (int r = 0; r < rows; ++r) {
    cv::rectangle(image, cv::Rect(left + r * cell, top + r * cell, cell + 1, cell + 1), kInk, 1);
  }

  // Column names: written across a strip, one per cell-high row, then turned
  // a quarter anticlockwise so they read upwards from the matrix.
  cv::Mat strip(columns * cell, g.column_label_height, CV_8UC3, cv::Scalar(255, 255, 255));
  const std::vector<std::string> names = column_names(class_names);
  for (int c = 0; c < columns; ++c) {
    cv::putText(strip, names[c], {kPad, c * cell + cell / 2 + 5}, kFont, kLabelScale, kInk, 1, cv::LINE_AA);
  }
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  turned.copyTo(image(cv::Rect(left, top - g.column_label_height, turned.cols, turned.rows)));
  return image;
}

void write_confusion_png(const std::filesystem::path& path, const SemanticConfusion& confusion,
                         std::span<const std::string> class_names, const std::string& title) {
  const cv::Mat image = draw_confusion_matrix(confusion, class_names, title);
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) throw std::runtime_error(path.string() + ": cannot encode the PNG");
  write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace semfuse::host
