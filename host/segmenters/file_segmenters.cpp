#include "host/segmenters/file_segmenters.h"

#include <cmath>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "host/scan/image_signature.h"

namespace semfuse::host {

namespace fs = std::filesystem;

namespace {

void require_folder(const fs::path& dir, const std::string& spec) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw ScanError(dir.string() + ": " + (fs::exists(dir, ec) ? "not a folder" : "no such folder") + " (--semantics " +
                    spec + ")");
  }
}

std::string shape_text(const std::vector<uint64_t>& shape) {
  std::ostringstream s;
  s << "(";
  for (size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  s << ")";
  return s.str();
}

}  // namespace

fs::path frame_file(const fs::path& dir, uint32_t frame_number, size_t position, const std::string& extension) {
  const fs::path by_number = dir / (std::to_string(frame_number) + extension);
  std::error_code ec;
  if (fs::is_regular_file(by_number, ec)) return by_number;
  const fs::path by_position = dir / (std::to_string(position) + extension);
  if (position != frame_number && fs::is_regular_file(by_position, ec)) return by_position;
  std::string message = by_number.string() + ": no such file (frame " + std::to_string(frame_number);
  if (position != frame_number) message += "; nor " + by_position.string() + " for its position " + std::to_string(position);
  throw ScanError(message + ")");
}

ClassConfidences confidences_from_npy(const NpyArray& array, uint32_t classes, bool logits, const std::string& file) {
  std::vector<uint64_t> shape = array.shape;
  // A batch of one, as a network's forward pass returns it.
  if (shape.size() == 4 && shape[0] == 1) shape.erase(shape.begin());
  if (shape.size() != 3) {
    throw ScanError(file + ": shape " + shape_text(array.shape) + " is not CxHxW or HxWxC (" +
                    std::to_string(classes) + " classes)");
  }
  const bool first = shape[0] == classes, last = shape[2] == classes;
  if (first && last) {
    throw ScanError(file + ": shape " + shape_text(array.shape) + " is ambiguous: both the first and the last axis have " +
                    std::to_string(classes) + " entries, the class count");
  }
  if (!first && !last) {
    throw ScanError(file + ": shape " + shape_text(array.shape) + " has no class axis of " + std::to_string(classes) +
                    " entries (first or last): the class count does not match the run's class set");
  }
  const uint64_t height = first ? shape[1] : shape[0];
  const uint64_t width = first ? shape[2] : shape[1];
  if (width == 0 || height == 0 || width > 65535 || height > 65535) {
    throw ScanError(file + ": shape " + shape_text(array.shape) + " gives a " + std::to_string(width) + "x" +
                    std::to_string(height) + " image");
  }

  ClassConfidences out = ClassConfidences::zeros(static_cast<uint32_t>(width), static_cast<uint32_t>(height), classes);
  const size_t pixels = out.pixel_count();
  std::vector<float> v(classes);
  for (size_t p = 0; p < pixels; ++p) {
    // Gather pixel p's vector from either layout.
    for (uint32_t c = 0; c < classes; ++c) v[c] = array.values[first ? c * pixels + p : p * classes + c];
    auto where = [&] {
      return " at pixel (" + std::to_string(p % width) + ", " + std::to_string(p / width) + ")";
    };
    float* dst = out.values.data() + p * classes;
    if (logits) {
      float top = v[0];
      for (float x : v) {
        if (!std::isfinite(x)) throw ScanError(file + ": logit " + std::to_string(x) + where());
        top = std::max(top, x);
      }
      // Subtracting the largest logit keeps exp() in range.
      double sum = 0;
      for (uint32_t c = 0; c < classes; ++c) sum += dst[c] = std::exp(v[c] - top);
      for (uint32_t c = 0; c < classes; ++c) dst[c] = static_cast<float>(dst[c] / sum);
    } else {
      double sum = 0;
      for (float x : v) {
        // A little slack for float16 rounding; beyond it, these are not
        // probabilities (most likely logits).
        if (!(x >= -1e-3f && x <= 1.001f)) {
          throw ScanError(file + ": value " + std::to_string(x) + where() +
                          " is not a probability in [0, 1] (logits? use --semantics npy-logits:DIR)");
        }
        sum += std::max(x, 0.0f);
      }
      if (sum <= 0) continue;  // no information
      for (uint32_t c = 0; c < classes; ++c) dst[c] = static_cast<float>(std::max(v[c], 0.0f) / sum);
    }
  }
  return out;
}

ClassConfidences one_hot(const std::vector<int16_t>& classes_of_pixels, uint32_t width, uint32_t height,
                         uint32_t classes) {
  ClassConfidences out = ClassConfidences::zeros(width, height, classes);
  for (size_t p = 0; p < classes_of_pixels.size(); ++p) {
    const int16_t c = classes_of_pixels[p];
    if (c >= 0) out.values[p * classes + static_cast<size_t>(c)] = 1.0f;
  }
  return out;
}

NpySegmenter::NpySegmenter(fs::path dir, const ClassSet& classes, bool logits)
    : dir_(std::move(dir)), classes_(static_cast<uint32_t>(classes.size())), logits_(logits) {
  require_folder(dir_, describe());
}

std::string NpySegmenter::describe() const { return (logits_ ? "npy-logits:" : "npy:") + dir_.string(); }

ClassConfidences NpySegmenter::segment(const Frame& frame, size_t position) {
  const fs::path file = frame_file(dir_, frame.index, position, ".npy");
  return confidences_from_npy(read_npy(file), classes_, logits_, file.string());
}

LabelPngSegmenter::LabelPngSegmenter(fs::path dir, const ClassSet& classes, PixelBudget budget)
    : dir_(std::move(dir)),
      classes_(static_cast<uint32_t>(classes.size())),
      table_(LabelClassTable::from_class_ids(classes)),
      budget_(std::move(budget)) {
  require_folder(dir_, describe());
}

std::string LabelPngSegmenter::describe() const { return "png:" + dir_.string(); }

uint64_t LabelPngSegmenter::output_pixels(const ScanInfo& scan) const {
  return budget_.pixels() ? budget_.pixels() : Segmenter::output_pixels(scan);
}

ClassConfidences LabelPngSegmenter::segment(const Frame& frame, size_t position) {
  const fs::path file = frame_file(dir_, frame.index, position, ".png");
  require_image_file(file, ImageFormat::png);
  if (const std::optional<ImageSize> size = png_file_size(file)) budget_.check(file.string(), *size);
  const cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (image.empty()) throw ScanError(file.string() + ": not a readable PNG image");
  if (image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_16U)) {
    throw ScanError(file.string() + ": expected a one-channel 8- or 16-bit label image, found " +
                    std::to_string(image.channels()) + " channel(s) of " +
                    (image.depth() == CV_8U ? "8" : image.depth() == CV_16U ? "16" : "other") + "-bit samples");
  }
  cv::Mat ids;
  image.convertTo(ids, CV_16U);
  const std::vector<uint16_t> pixels(ids.begin<uint16_t>(), ids.end<uint16_t>());
  return one_hot(table_.classes_of(pixels, file.string()), static_cast<uint32_t>(ids.cols),
                 static_cast<uint32_t>(ids.rows), classes_);
}

}  // namespace semfuse::host
