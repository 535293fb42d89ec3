#include "host/scan/gray_png.h"

#include <libdeflate.h>

#include <cstdlib>
#include <cstring>
#include <memory>

#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

constexpr uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

uint32_t big_endian(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

[[noreturn]] void corrupt(const std::string& where, const std::string& why) {
  throw ScanError(where + ": not a readable PNG image (" + why + ")");
}

uint8_t paeth(uint8_t a, uint8_t b, uint8_t c) {
  const int p = int(a) + int(b) - int(c);
  const int pa = std::abs(p - int(a)), pb = std::abs(p - int(b)), pc = std::abs(p - int(c));
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// Undoes row filter `type` in place: `row` holds `n` bytes, `above` the
// previous row unfiltered (zeros for the first), `bpp` bytes a pixel.
bool unfilter(uint8_t type, uint8_t* row, const uint8_t* above, size_t n, size_t bpp) {
  switch (type) {
    case 0:
      return true;
    case 1:
      // Sub, the filter flat label rows take: a running sum per byte of
      // the pixel, kept in a register (through memory, each byte would
      // wait on the store of the one before it).
      for (size_t lane = 0; lane < bpp && lane < n; ++lane) {
        uint8_t sum = row[lane];
        for (size_t i = lane + bpp; i < n; i += bpp) row[i] = sum = uint8_t(sum + row[i]);
      }
      return true;
    case 2:
      for (size_t i = 0; i < n; ++i) row[i] = uint8_t(row[i] + above[i]);
      return true;
    case 3:
      for (size_t i = 0; i < n; ++i) row[i] = uint8_t(row[i] + ((i >= bpp ? row[i - bpp] : 0) + above[i]) / 2);
      return true;
    case 4:
      for (size_t i = 0; i < n; ++i) {
        row[i] = uint8_t(row[i] + paeth(i >= bpp ? row[i - bpp] : 0, above[i], i >= bpp ? above[i - bpp] : 0));
      }
      return true;
    default:
      return false;
  }
}

// Under libFuzzer (tests/fuzz) checksums are not checked, so that mutated
// inputs reach the chunk, filter and pixel code instead of stopping at a
// CRC or an Adler-32 no mutation gets right.
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
constexpr bool kCheckSums = false;
#else
constexpr bool kCheckSums = true;
#endif

}  // namespace

std::optional<GrayImage> decode_gray_png(std::span<const uint8_t> bytes, const std::string& where,
                                         uint64_t max_pixels) {
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kSignature, 8) != 0) corrupt(where, "no PNG signature");
  uint32_t width = 0, height = 0, bit_depth = 0;
  bool have_header = false, ended = false;
  std::vector<uint8_t> compressed;
  size_t at = 8;
  while (!ended) {
    if (bytes.size() - at < 12) corrupt(where, "truncated chunk");
    const uint32_t length = big_endian(&bytes[at]);
    const uint8_t* type = &bytes[at + 4];
    if (length > bytes.size() - at - 12) corrupt(where, "a chunk runs past the end of the file");
    const uint8_t* data = type + 4;
    const bool header = std::memcmp(type, "IHDR", 4) == 0, image_data = std::memcmp(type, "IDAT", 4) == 0;
    if (header || image_data) {
      const uint32_t crc = big_endian(data + length);
      if (kCheckSums && libdeflate_crc32(0, type, size_t(length) + 4) != crc) corrupt(where, "bad chunk CRC");
    }
    if (!have_header && !header) corrupt(where, "IHDR is not the first chunk");
    if (header) {
      if (have_header || length != 13) corrupt(where, "bad IHDR");
      have_header = true;
      width = big_endian(data);
      height = big_endian(data + 4);
      bit_depth = data[8];
      const uint8_t color_type = data[9], compression = data[10], filter = data[11], interlace = data[12];
      if (width == 0 || height == 0 || width > 0x7FFFFFFFu || height > 0x7FFFFFFFu) corrupt(where, "bad image size");
      if (compression != 0 || filter != 0 || interlace > 1) corrupt(where, "bad IHDR");
      if (color_type != 0 || (bit_depth != 8 && bit_depth != 16) || interlace != 0) return std::nullopt;
      if (max_pixels != 0 && uint64_t(width) * height > max_pixels) {
        corrupt(where, std::to_string(width) + "x" + std::to_string(height) + " pixels, more than " +
                           std::to_string(max_pixels));
      }
    } else if (image_data) {
      compressed.insert(compressed.end(), data, data + length);
    } else if (std::memcmp(type, "IEND", 4) == 0) {
      ended = true;
    } else if (!(type[0] & 0x20)) {
      return std::nullopt;  // another critical chunk (PLTE): the general decoder's
    }
    at += size_t(length) + 12;
  }
  if (compressed.empty()) corrupt(where, "no image data");

  const size_t bpp = bit_depth / 8;
  const size_t row_bytes = size_t(width) * bpp;
  std::vector<uint8_t> raw((row_bytes + 1) * height);
  const std::unique_ptr<libdeflate_decompressor, decltype(&libdeflate_free_decompressor)> inflater(
      libdeflate_alloc_decompressor(), &libdeflate_free_decompressor);
  if (!inflater) throw std::bad_alloc();
  size_t got = 0;
  const libdeflate_result rc =
      kCheckSums || compressed.size() < 2
          ? libdeflate_zlib_decompress(inflater.get(), compressed.data(), compressed.size(), raw.data(), raw.size(), &got)
          : libdeflate_deflate_decompress(inflater.get(), compressed.data() + 2, compressed.size() - 2, raw.data(),
                                          raw.size(), &got);
  if (rc != LIBDEFLATE_SUCCESS || got != raw.size()) corrupt(where, "image data corrupt or of the wrong size");

  GrayImage image;
  image.width = width;
  image.height = height;
  image.pixels.resize(size_t(width) * height);
  std::vector<uint8_t> zeros(row_bytes, 0);
  const uint8_t* above = zeros.data();
  uint16_t* out = image.pixels.data();
  for (uint32_t y = 0; y < height; ++y) {
    uint8_t* row = raw.data() + y * (row_bytes + 1);
    if (!unfilter(row[0], row + 1, above, row_bytes, bpp)) corrupt(where, "unknown row filter");
    const uint8_t* p = row + 1;
    if (bpp == 1) {
      for (uint32_t x = 0; x < width; ++x) *out++ = p[x];
    } else {
      for (uint32_t x = 0; x < width; ++x) *out++ = uint16_t((p[2 * x] << 8) | p[2 * x + 1]);
    }
    above = row + 1;
  }
  return image;
}

}  // namespace semfuse::host
