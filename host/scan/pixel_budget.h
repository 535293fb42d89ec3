#pragma once
// Pixel budgets for the images read beside a scan's own frames (ScanNet's
// label-filt and instance-filt PNGs, a segmenter's argmax PNGs), checked
// against the size a PNG declares in its header before it is decoded: an
// 8000x8000 label image is a 568 KB file that takes 128 MB to decode and,
// one-hot at 20 classes, 5 GB to use. docs/design.md ("Memory budget").
//
// An annotation image may hold at most kAnnotationPixelFactor times the
// pixels of the larger of the scan's depth and colour images: ScanNet's
// label images have the colour image's size (1296x968 beside 640x480
// depth), so 4x leaves room for any registered annotation while bounding
// what each frame in flight can hold.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

#include "host/scan/scan_source.h"

namespace semfuse::host {

struct ImageSize {
  uint32_t width = 0, height = 0;
  uint64_t pixels() const { return uint64_t(width) * height; }
};

// The width and height of a PNG's IHDR; nothing when `head` (the first 24
// bytes at least) is not a PNG's beginning.
std::optional<ImageSize> png_size(std::span<const uint8_t> head);
// The same for a file, reading its first 24 bytes; nothing when it cannot
// be read or is no PNG (the decoder then says what is wrong).
std::optional<ImageSize> png_file_size(const std::filesystem::path& path);

constexpr uint64_t kAnnotationPixelFactor = 4;

class PixelBudget {
 public:
  PixelBudget() = default;  // no budget: every size passes
  PixelBudget(uint64_t pixels, std::string basis) : pixels_(pixels), basis_(std::move(basis)) {}
  // kAnnotationPixelFactor times the larger of `scan`'s depth and colour
  // images.
  static PixelBudget for_annotations(const ScanInfo& scan);

  uint64_t pixels() const { return pixels_; }  // 0: none
  // Throws ScanError when `size` is over the budget: "<where>: 8000x8000
  // pixels, over the annotation pixel budget of 19200 (4 x the scan's
  // 80x60 depth image); ...".
  void check(const std::string& where, ImageSize size) const;

 private:
  uint64_t pixels_ = 0;
  std::string basis_;
};

}  // namespace semfuse::host
