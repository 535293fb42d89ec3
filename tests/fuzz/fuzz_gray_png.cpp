// Grey PNGs (host/scan/gray_png.h), ScanNet's label-filt and instance-filt
// images: decode_gray_png on the bytes, and where it gives an image and
// OpenCV decodes the same bytes too, both must read the same pixels.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.h"
#include "host/scan/gray_png.h"
#include "host/scan/scan_source.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  std::optional<host::GrayImage> image;
  fuzz::expect_clean<host::ScanError>("label.png", [&] { image = host::decode_gray_png(bytes, "label.png", 1u << 22); });
  if (!image) return 0;
  if (image->pixels.size() != size_t(image->width) * image->height) fuzz::finding("pixels do not fill the image");
  cv::Mat reference;
  try {
    reference = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    return 0;  // OpenCV refuses what this decoder reads (a bad ancillary CRC, say)
  }
  if (reference.empty() || (reference.type() != CV_8UC1 && reference.type() != CV_16UC1)) return 0;
  if (uint32_t(reference.cols) != image->width || uint32_t(reference.rows) != image->height) {
    fuzz::finding("another size than OpenCV's");
  }
  cv::Mat wide;
  reference.convertTo(wide, CV_16UC1);
  for (uint32_t y = 0; y < image->height; ++y) {
    for (uint32_t x = 0; x < image->width; ++x) {
      if (wide.at<uint16_t>(int(y), int(x)) != image->pixels[size_t(y) * image->width + x]) {
        fuzz::finding("another pixel than OpenCV's at " + std::to_string(x) + "," + std::to_string(y));
      }
    }
  }
  return 0;
}
