#include "host/scan/pixel_budget.h"

#include <algorithm>
#include <array>
#include <fstream>

namespace semfuse::host {
namespace {

constexpr std::array<uint8_t, 8> kPngSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr size_t kHeadBytes = 24;  // signature, IHDR length and type, width, height

uint32_t big_endian(const uint8_t* p) {
  return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | uint32_t(p[3]);
}

std::string size_text(uint32_t width, uint32_t height) { return std::to_string(width) + "x" + std::to_string(height); }

}  // namespace

std::optional<ImageSize> png_size(std::span<const uint8_t> head) {
  if (head.size() < kHeadBytes) return std::nullopt;
  for (size_t i = 0; i < kPngSignature.size(); ++i) {
    if (head[i] != kPngSignature[i]) return std::nullopt;
  }
  const uint8_t* ihdr = head.data() + 12;
  if (ihdr[0] != 'I' || ihdr[1] != 'H' || ihdr[2] != 'D' || ihdr[3] != 'R') return std::nullopt;
  return ImageSize{big_endian(head.data() + 16), big_endian(head.data() + 20)};
}

std::optional<ImageSize> png_file_size(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<uint8_t, kHeadBytes> head{};
  if (!in.read(reinterpret_cast<char*>(head.data()), head.size())) return std::nullopt;
  return png_size(head);
}

PixelBudget PixelBudget::for_annotations(const ScanInfo& scan) {
  const uint64_t depth = uint64_t(scan.depth_width) * scan.depth_height;
  const uint64_t color = uint64_t(scan.color_width) * scan.color_height;
  const bool by_color = color > depth;
  const std::string image = by_color ? size_text(scan.color_width, scan.color_height) + " colour image"
                                     : size_text(scan.depth_width, scan.depth_height) + " depth image";
  return PixelBudget(kAnnotationPixelFactor * std::max(depth, color),
                     std::to_string(kAnnotationPixelFactor) + " x the scan's " + image);
}

void PixelBudget::check(const std::string& where, ImageSize size) const {
  if (pixels_ == 0 || size.pixels() <= pixels_) return;
  throw ScanError(where + ": " + size_text(size.width, size.height) + " pixels, over the annotation pixel budget of " +
                  std::to_string(pixels_) + " (" + basis_ +
                  "); an annotation image must match the frames it annotates (resample it to the colour or depth "
                  "image's size)");
}

}  // namespace semfuse::host
