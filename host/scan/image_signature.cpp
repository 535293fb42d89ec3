#include "host/scan/image_signature.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <string>

#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

constexpr uint8_t kPngSignature[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
constexpr uint8_t kJpegSignature[] = {0xff, 0xd8, 0xff};

std::span<const uint8_t> signature(ImageFormat format) {
  if (format == ImageFormat::jpeg) return kJpegSignature;
  return kPngSignature;
}

}  // namespace

const char* image_format_name(ImageFormat format) { return format == ImageFormat::jpeg ? "JPEG" : "PNG"; }

ImageFormat image_format_of(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" ? ImageFormat::jpeg : ImageFormat::png;
}

bool has_image_signature(std::span<const uint8_t> bytes, ImageFormat format) {
  const std::span<const uint8_t> expected = signature(format);
  return bytes.size() >= expected.size() && std::memcmp(bytes.data(), expected.data(), expected.size()) == 0;
}

void require_image_file(const std::filesystem::path& file, ImageFormat format) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return;
  uint8_t head[sizeof kPngSignature] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  const auto got = static_cast<size_t>(in.gcount());
  if (!has_image_signature(std::span<const uint8_t>(head, got), format)) {
    const char* name = image_format_name(format);
    throw ScanError(file.string() + ": not a readable " + name + " image (it does not start with the " + name +
                    " signature)");
  }
}

}  // namespace semfuse::host
