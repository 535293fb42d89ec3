#pragma once
// The first bytes of the PNG and JPEG images scans hold, checked before
// OpenCV decodes them. cv::imread and cv::imdecode pick a decoder from the
// content, not the name, among every format OpenCV was built with (Debian's
// has DICOM through GDCM, JPEG 2000, TIFF, OpenEXR, WebP, PFM and more), so
// any of those parsers could be handed a file that calls itself a PNG: a
// 157-byte DICOM file named frame-000000.color.png asked GDCM for 3.2 GB
// (tests/fuzz/fuzz_frame_folder). Scans and label images are PNG or JPEG.

#include <cstdint>
#include <filesystem>
#include <span>

namespace semfuse::host {

enum class ImageFormat { png, jpeg };

// "PNG" or "JPEG", for messages.
const char* image_format_name(ImageFormat format);

// JPEG for a .jpg or .jpeg file (any case), PNG otherwise.
ImageFormat image_format_of(const std::filesystem::path& file);

// Whether `bytes` starts with the format's signature: the 8-byte PNG
// signature, or a JPEG's start-of-image marker (FF D8 FF).
bool has_image_signature(std::span<const uint8_t> bytes, ImageFormat format);

// Throws ScanError "<file>: not a readable PNG image (it does not start
// with the PNG signature)" unless the file starts with `format`'s
// signature. A file that cannot be opened passes: the caller's decode fails
// next and says so, as it did before this check.
void require_image_file(const std::filesystem::path& file, ImageFormat format);

}  // namespace semfuse::host
