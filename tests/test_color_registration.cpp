// Colour registered to depth (host/scan/color_registration.h): how much a
// JPEG decoder may shrink colour finer than depth, the camera of the shrunk
// image, the separable resampling for cameras on one rig pose against the
// general per-point mapping, and a .sens whose JPEG colour is decoded
// reduced (host/scan/sens_file.h).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>

#include "host/scan/color_registration.h"
#include "host/scan/scan_source.h"
#include "host/scan/sens_file.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using host::RigCamera;

RigCamera camera(uint32_t w, uint32_t h, float f, float cx, float cy) {
  RigCamera c;
  c.width = w;
  c.height = h;
  c.intrinsics = {f, f, cx, cy};
  return c;
}

TEST(ColorRegistration, ReductionLeavesColourAtLeastAsFineAsDepth) {
  const RigCamera depth = camera(640, 480, 577.87f, 319.5f, 239.5f);
  EXPECT_EQ(host::color_reduction_for(camera(1296, 968, 1170.19f, 647.75f, 483.75f), depth), 2u);
  EXPECT_EQ(host::color_reduction_for(camera(640, 480, 577.87f, 319.5f, 239.5f), depth), 1u);
  EXPECT_EQ(host::color_reduction_for(camera(2560, 1920, 1, 1, 1), depth), 4u);
  EXPECT_EQ(host::color_reduction_for(camera(8000, 6000, 1, 1, 1), depth), 8u);
  // 162x121 over 80x60: halved it is 81x61 (rounded up), quartered 41x31.
  EXPECT_EQ(host::color_reduction_for(camera(162, 121, 1, 1, 1), camera(80, 60, 1, 1, 1)), 2u);
  EXPECT_EQ(host::color_reduction_for(camera(157, 121, 1, 1, 1), camera(80, 60, 1, 1, 1)), 1u);
}

TEST(ColorRegistration, ReducedCameraKeepsPixelCentres) {
  const RigCamera c = host::reduced_camera(camera(1296, 968, 1170.19f, 647.75f, 483.75f), 2);
  EXPECT_EQ(c.width, 648u);
  EXPECT_EQ(c.height, 484u);
  EXPECT_FLOAT_EQ(c.intrinsics.fx, 585.095f);
  // Reduced pixel j covers full pixels 2j and 2j + 1: its centre is 2j + 0.5.
  EXPECT_FLOAT_EQ(c.intrinsics.cx, 323.625f);
  EXPECT_FLOAT_EQ(c.intrinsics.cy, 241.625f);
  EXPECT_EQ(host::reduced_camera(camera(81, 61, 10, 40, 30), 2).width, 41u);
  // Unreduced, the very camera (so equal cameras stay an identity registration).
  const RigCamera sample = camera(640, 480, 615.195f, 255.73f, 247.519f);  // cx + 0.5 rounds: 256.23
  EXPECT_EQ(host::reduced_camera(sample, 1).intrinsics.cx, sample.intrinsics.cx);
  EXPECT_TRUE(host::ColorRegistration(sample, host::reduced_camera(sample, 1)).is_identity());
}

// Cameras on one rig pose: every depth pixel's colour lies on its ray, so
// the separable path must give what the per-point path gives (forced here
// by a colour camera 1 nm off the depth camera), to a level of rounding.
TEST(ColorRegistration, SeparablePathMatchesThePerPointMapping) {
  const RigCamera depth = camera(80, 60, 72.2f, 39.5f, 29.5f);
  const RigCamera color = camera(162, 121, 146.3f, 80.53f, 60.03f);
  RigCamera shifted = color;
  shifted.camera_to_rig(0, 3) = 1e-9;
  std::vector<uint8_t> rgb(162 * 121 * 3);
  std::mt19937 rng(3);
  for (auto& b : rgb) b = uint8_t(rng());
  std::vector<uint16_t> depth_mm(80 * 60);
  for (size_t i = 0; i < depth_mm.size(); ++i) depth_mm[i] = i % 7 == 0 ? 0 : uint16_t(500 + i % 3000);
  const host::ColorRegistration separable(depth, color), general(depth, shifted);
  const std::vector<uint32_t> a = separable.apply(rgb.data(), depth_mm.data(), 0.001f);
  const std::vector<uint32_t> b = general.apply(rgb.data(), depth_mm.data(), 0.001f);
  ASSERT_EQ(a.size(), b.size());
  int worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    for (int c = 0; c < 4; ++c) worst = std::max(worst, std::abs(int((a[i] >> (8 * c)) & 0xFF) - int((b[i] >> (8 * c)) & 0xFF)));
  }
  EXPECT_LE(worst, 1);
}

// A .sens with 162x121 JPEG colour over 80x60 depth: its colour decodes at
// 81x61 reduced by 2, close to the full image averaged 2x2; a scan source
// reads it so and registers it with the reduced camera.
TEST(SensReducedColour, DecodesHalfSizeAndRegistersIt) {
  const fs::path dir = fs::temp_directory_path() / ("semfuse-test-reduced-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  host::SensHeader h;
  h.color_width = 162;
  h.color_height = 121;
  h.depth_width = 80;
  h.depth_height = 60;
  h.color_intrinsic(0, 0) = h.color_intrinsic(1, 1) = 146.3f;
  h.color_intrinsic(0, 2) = 80.53f;
  h.color_intrinsic(1, 2) = 60.03f;
  h.depth_intrinsic(0, 0) = h.depth_intrinsic(1, 1) = 72.2f;
  h.depth_intrinsic(0, 2) = 39.5f;
  h.depth_intrinsic(1, 2) = 29.5f;
  // A smooth colour ramp: R along x, G along y.
  std::vector<uint8_t> rgb(162 * 121 * 3);
  for (uint32_t y = 0; y < 121; ++y) {
    for (uint32_t x = 0; x < 162; ++x) {
      uint8_t* p = &rgb[(y * 162 + x) * 3];
      p[0] = uint8_t(x * 255 / 161);
      p[1] = uint8_t(y * 255 / 120);
      p[2] = 128;
    }
  }
  const std::vector<uint16_t> depth(80 * 60, 1500);
  {
    host::SensWriter writer(dir / "s.sens", h, 95);
    writer.add_frame(rgb, depth, Eigen::Matrix4d::Identity());
    writer.finish();
  }
  const host::SensReader reader(dir / "s.sens");
  const host::SensImages full = reader.read_frame(0), half = reader.read_frame(0, 2);
  EXPECT_EQ(full.rgb_width, 162u);
  EXPECT_EQ(half.rgb_width, 81u);
  EXPECT_EQ(half.rgb_height, 61u);
  ASSERT_EQ(half.rgb.size(), 81u * 61u * 3u);
  cv::Mat averaged;
  cv::resize(cv::Mat(121, 162, CV_8UC3, rgb.data()), averaged, cv::Size(81, 61), 0, 0, cv::INTER_AREA);
  for (uint32_t y = 0; y < 60; y += 7) {
    for (uint32_t x = 0; x < 81; x += 5) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(half.rgb[(y * 81 + x) * 3 + c], averaged.at<cv::Vec3b>(int(y), int(x))[c], 6) << x << "," << y;
      }
    }
  }
  EXPECT_THROW(reader.read_frame(0, 3), std::invalid_argument);

  // Through the scan source: depth pixel (u, v) sees the colour ramp where
  // the full image's camera puts its ray.
  const auto scan = host::open_scan(dir / "s.sens");
  const host::Frame f = scan->read_frame(0);
  ASSERT_EQ(f.rgba.size(), 80u * 60u);
  for (uint32_t v = 2; v < 58; v += 5) {
    for (uint32_t u = 2; u < 78; u += 5) {
      const double x = 146.3 * (u - 39.5) / 72.2 + 80.53, y = 146.3 * (v - 29.5) / 72.2 + 60.03;
      EXPECT_NEAR(double(f.rgba[v * 80 + u] & 0xFF), x * 255 / 161, 5) << u << "," << v;
      EXPECT_NEAR(double((f.rgba[v * 80 + u] >> 8) & 0xFF), y * 255 / 120, 5) << u << "," << v;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace semfuse::test
