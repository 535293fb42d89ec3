#pragma once
// Grayscale PNGs (ScanNet's label-filt and instance-filt images: 16-bit
// label ids, 8-bit instance ids), decoded with libdeflate. Annotation
// images are flat regions compressed 100-200:1, and zlib inflates such
// long repeats byte by byte: a 1296x968 label image took 8.1 ms through
// OpenCV (5.2 of them inflating), 0.14 ms inflating with libdeflate.
//
// Only what such images are is decoded here: colour type 0 (grey), 8 or
// 16 bits, no interlacing, all five row filters. Any other kind of PNG is
// left to the caller's general decoder (std::nullopt), and so are PNGs
// with critical chunks other than IHDR, IDAT and IEND. The chunk structure
// and the CRCs of IHDR and IDAT are checked, and the image data must
// inflate (Adler-32 included) to exactly the image's bytes.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace semfuse::host {

struct GrayImage {
  uint32_t width = 0, height = 0;
  std::vector<uint16_t> pixels;  // row-major, 8-bit values widened
};

// Decodes `bytes`, a whole PNG file. Throws ScanError "<where>: not a
// readable PNG image (...)" for a corrupt one and for one of more than
// `max_pixels` pixels (0: any size), checked before any allocation.
std::optional<GrayImage> decode_gray_png(std::span<const uint8_t> bytes, const std::string& where,
                                         uint64_t max_pixels);

}  // namespace semfuse::host
