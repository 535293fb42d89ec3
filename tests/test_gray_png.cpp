// The grey PNG decoder (host/scan/gray_png.h) reads what OpenCV reads, for
// 8- and 16-bit images and every row filter, leaves other PNGs to OpenCV,
// and refuses corrupt ones naming the file.
#include <gtest/gtest.h>
#include <zlib.h>

#include <opencv2/imgcodecs.hpp>
#include <random>

#include "host/scan/gray_png.h"
#include "host/scan/scan_source.h"

namespace semfuse::test {
namespace {

using host::decode_gray_png;

std::vector<uint8_t> encode(const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(".png", image, bytes));
  return bytes;
}

std::vector<uint16_t> pixels_of(const cv::Mat& image) {
  cv::Mat wide;
  image.convertTo(wide, CV_16UC1);
  return std::vector<uint16_t>(wide.begin<uint16_t>(), wide.end<uint16_t>());
}

// Flat regions (as label images are) and noise, 8- and 16-bit.
cv::Mat test_image(int type, bool noisy) {
  cv::Mat image(37, 53, type);
  std::mt19937 rng(7);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const uint32_t v = noisy ? rng() : (x / 9) * 1000 + (y / 7) * 13;
      if (type == CV_8UC1) image.at<uint8_t>(y, x) = uint8_t(v);
      else image.at<uint16_t>(y, x) = uint16_t(v);
    }
  }
  return image;
}

void put_be(std::vector<uint8_t>& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(uint8_t(v >> s));
}

void put_chunk(std::vector<uint8_t>& out, const char* type, const std::vector<uint8_t>& data) {
  put_be(out, uint32_t(data.size()));
  std::vector<uint8_t> body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  out.insert(out.end(), body.begin(), body.end());
  put_be(out, uint32_t(crc32(0, body.data(), uInt(body.size()))));
}

// A PNG with the rows filtered as given (one filter type per row, cycling),
// which OpenCV's encoder would choose for itself.
std::vector<uint8_t> png_with_filters(const std::vector<uint8_t>& samples, uint32_t width, uint32_t height,
                                      uint32_t bytes_per_pixel, const std::vector<uint8_t>& filters) {
  const size_t row = size_t(width) * bytes_per_pixel;
  std::vector<uint8_t> raw;
  for (uint32_t y = 0; y < height; ++y) {
    const uint8_t f = filters[y % filters.size()];
    raw.push_back(f);
    const uint8_t* cur = &samples[y * row];
    const uint8_t* up = y > 0 ? &samples[(y - 1) * row] : nullptr;
    for (size_t i = 0; i < row; ++i) {
      const int a = i >= bytes_per_pixel ? cur[i - bytes_per_pixel] : 0, b = up ? up[i] : 0;
      const int c = up && i >= bytes_per_pixel ? up[i - bytes_per_pixel] : 0;
      int predictor = 0;
      if (f == 1) predictor = a;
      if (f == 2) predictor = b;
      if (f == 3) predictor = (a + b) / 2;
      if (f == 4) {
        const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
        predictor = pa <= pb && pa <= pc ? a : (pb <= pc ? b : c);
      }
      raw.push_back(uint8_t(cur[i] - predictor));
    }
  }
  uLongf size = compressBound(uLong(raw.size()));
  std::vector<uint8_t> z(size);
  EXPECT_EQ(compress2(z.data(), &size, raw.data(), uLong(raw.size()), 6), Z_OK);
  z.resize(size);
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<uint8_t> ihdr;
  put_be(ihdr, width);
  put_be(ihdr, height);
  ihdr.insert(ihdr.end(), {uint8_t(8 * bytes_per_pixel), 0, 0, 0, 0});
  put_chunk(png, "IHDR", ihdr);
  put_chunk(png, "tEXt", {'a', 0, 'b'});
  // The image data split over two chunks, as encoders may.
  put_chunk(png, "IDAT", std::vector<uint8_t>(z.begin(), z.begin() + z.size() / 2));
  put_chunk(png, "IDAT", std::vector<uint8_t>(z.begin() + z.size() / 2, z.end()));
  put_chunk(png, "IEND", {});
  return png;
}

TEST(GrayPng, ReadsWhatOpenCvReads) {
  for (const int type : {CV_8UC1, CV_16UC1}) {
    for (const bool noisy : {false, true}) {
      const cv::Mat image = test_image(type, noisy);
      const std::optional<host::GrayImage> got = decode_gray_png(encode(image), "x.png", 0);
      ASSERT_TRUE(got.has_value());
      EXPECT_EQ(got->width, 53u);
      EXPECT_EQ(got->height, 37u);
      EXPECT_EQ(got->pixels, pixels_of(image)) << type << noisy;
    }
  }
}

TEST(GrayPng, EveryRowFilter) {
  for (const uint32_t bpp : {1u, 2u}) {
    const cv::Mat image = test_image(bpp == 1 ? CV_8UC1 : CV_16UC1, true);
    std::vector<uint8_t> samples;  // big-endian, as PNG stores them
    for (int y = 0; y < image.rows; ++y) {
      for (int x = 0; x < image.cols; ++x) {
        if (bpp == 1) samples.push_back(image.at<uint8_t>(y, x));
        else samples.insert(samples.end(), {uint8_t(image.at<uint16_t>(y, x) >> 8), uint8_t(image.at<uint16_t>(y, x))});
      }
    }
    const std::vector<uint8_t> png = png_with_filters(samples, 53, 37, bpp, {0, 1, 2, 3, 4, 4, 3});
    const std::optional<host::GrayImage> got = decode_gray_png(png, "x.png", 0);
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(got->pixels, pixels_of(image)) << bpp;
    EXPECT_EQ(got->pixels, pixels_of(cv::imdecode(png, cv::IMREAD_UNCHANGED))) << bpp;
  }
}

TEST(GrayPng, LeavesOtherPngsToTheGeneralDecoder) {
  const cv::Mat color(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  EXPECT_FALSE(decode_gray_png(encode(color), "x.png", 0).has_value());
}

void expect_refused(const std::vector<uint8_t>& png, const std::string& why, uint64_t max_pixels = 0) {
  try {
    decode_gray_png(png, "label-filt/3.png", max_pixels);
    ADD_FAILURE() << "accepted: " << why;
  } catch (const host::ScanError& e) {
    EXPECT_NE(std::string(e.what()).find("label-filt/3.png: not a readable PNG image"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
  }
}

TEST(GrayPng, RefusesCorruptImages) {
  const std::vector<uint8_t> good = encode(test_image(CV_16UC1, false));
  expect_refused(std::vector<uint8_t>(good.begin(), good.begin() + 5), "no PNG signature");
  expect_refused(std::vector<uint8_t>(good.begin(), good.end() - 20), "past the end");
  std::vector<uint8_t> bad_crc = good;
  bad_crc[29] ^= 1;  // IHDR's CRC
  expect_refused(bad_crc, "bad chunk CRC");
  expect_refused(good, "more than", 100);
  // Image data that inflates to too few bytes: a 16-bit image's data
  // declared as an 8-bit image's wider one, CRC fixed up.
  std::vector<uint8_t> wider = good;
  wider[19] = 200;  // width's low byte: 53 -> 200
  const uLong crc = crc32(0, &wider[12], 17);
  for (int k = 0; k < 4; ++k) wider[29 + k] = uint8_t(crc >> (24 - 8 * k));
  expect_refused(wider, "wrong size");
}

}  // namespace
}  // namespace semfuse::test
