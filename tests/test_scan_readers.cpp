// The scan readers: ScanNet .sens (writer -> reader round trips for every
// compression, the byte layout against the format as documented, colour
// registration), ScanNet exported folders with label folders and zips,
// layout detection, invalid poses, frame selection, `semfuse info`, one test
// per kind of bad input (each error must name the file, and the frame), and
// a small .sens reconstructed end to end. Frames are small (64x48) so all of
// this runs in a few seconds.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>
#include <zip.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <tuple>

#include "host/cli/commands.h"
#include "host/io/ply_mesh_reader.h"
#include "host/pipeline/reconstruction.h"
#include "host/scan/camera_checks.h"
#include "host/scan/frame_prefetcher.h"
#include "host/scan/pixel_budget.h"
#include "host/scan/scan_source.h"
#include "host/scan/sens_file.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/handheld_trajectory.h"
#include "host/simulation/rgbd_renderer.h"
#include "host/simulation/rgbd_scan_writer.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using host::SensColorCompression;
using host::SensDepthCompression;

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("semfuse-readers-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Eigen::Matrix4f pinhole4(float fx, float fy, float cx, float cy) {
  Eigen::Matrix4f k = Eigen::Matrix4f::Identity();
  k(0, 0) = fx;
  k(1, 1) = fy;
  k(0, 2) = cx;
  k(1, 2) = cy;
  return k;
}

// Colour and depth cameras with one field of view: fx scales with width.
host::SensHeader small_header(uint32_t cw, uint32_t ch, uint32_t dw, uint32_t dh, SensColorCompression cc,
                              SensDepthCompression dc) {
  host::SensHeader h;
  h.sensor_name = "test sensor";
  h.depth_intrinsic = pinhole4(60.0f, 60.0f, (dw - 1) / 2.0f, (dh - 1) / 2.0f);
  const float s = float(cw) / float(dw);
  h.color_intrinsic = pinhole4(60.0f * s, 60.0f * s, (cw - 1) / 2.0f, (ch - 1) / 2.0f);
  h.color_compression = cc;
  h.depth_compression = dc;
  h.color_width = cw;
  h.color_height = ch;
  h.depth_width = dw;
  h.depth_height = dh;
  h.depth_shift = 1000.0f;
  return h;
}

// A smooth colour ramp that JPEG keeps within a few levels.
std::vector<uint8_t> smooth_rgb(uint32_t w, uint32_t h, int seed) {
  std::vector<uint8_t> rgb(size_t(w) * h * 3);
  for (uint32_t y = 0; y < h; ++y) {
    for (uint32_t x = 0; x < w; ++x) {
      uint8_t* p = &rgb[(size_t(y) * w + x) * 3];
      p[0] = static_cast<uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<uint8_t>(y * 255 / (h - 1));
      p[2] = static_cast<uint8_t>(60 + 20 * seed);
    }
  }
  return rgb;
}

// Every pixel different from its neighbours: any resampling would show.
std::vector<uint8_t> busy_rgb(uint32_t w, uint32_t h, int seed) {
  std::vector<uint8_t> rgb(size_t(w) * h * 3);
  for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<uint8_t>((i * 37 + seed * 101 + (i / 7) * 11) & 0xFF);
  return rgb;
}

std::vector<uint16_t> depth_pattern(uint32_t w, uint32_t h, int seed) {
  std::vector<uint16_t> d(size_t(w) * h);
  for (uint32_t y = 0; y < h; ++y) {
    for (uint32_t x = 0; x < w; ++x) {
      d[size_t(y) * w + x] = (x + y) % 17 == 0 ? 0 : static_cast<uint16_t>(800 + 13 * x + 7 * y + 50 * seed);
    }
  }
  return d;
}

Eigen::Matrix4d pose_for(int i) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = 0.25 * i;
  m(1, 3) = -0.5 + 0.125 * i;
  m(2, 3) = 1.5;
  return m;
}

// Writes `frames` frames of the given kinds; colour pattern as asked.
fs::path write_sens(const fs::path& file, const host::SensHeader& h, int frames, bool smooth = false,
                    const std::vector<int>& bad_poses = {}) {
  host::SensWriter writer(file, h, 95);
  for (int i = 0; i < frames; ++i) {
    const auto rgb = smooth ? smooth_rgb(h.color_width, h.color_height, i) : busy_rgb(h.color_width, h.color_height, i);
    Eigen::Matrix4d pose = pose_for(i);
    for (int b : bad_poses) {
      if (b == i) pose(1, 1) = b % 2 ? std::numeric_limits<double>::quiet_NaN() : -std::numeric_limits<double>::infinity();
    }
    writer.add_frame(rgb, depth_pattern(h.depth_width, h.depth_height, i), pose, 1000 + i, 2000 + i);
  }
  writer.finish();
  return file;
}

std::vector<char> read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& file, const std::vector<char>& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// An independent little-endian assembler for .sens bytes, straight from the
// format description: checks the writer, and builds files it refuses to.
struct SensBytes {
  std::vector<char> bytes;
  template <typename T>
  void put(T v) {
    const char* p = reinterpret_cast<const char*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void put_matrix(const Eigen::Matrix4f& m) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) put(m(r, c));
    }
  }
  void header(const host::SensHeader& h, uint64_t frames) {
    put(uint32_t(4));
    put(uint64_t(h.sensor_name.size()));
    bytes.insert(bytes.end(), h.sensor_name.begin(), h.sensor_name.end());
    put_matrix(h.color_intrinsic);
    put_matrix(h.color_extrinsic);
    put_matrix(h.depth_intrinsic);
    put_matrix(h.depth_extrinsic);
    put(int32_t(h.color_compression));
    put(int32_t(h.depth_compression));
    put(h.color_width);
    put(h.color_height);
    put(h.depth_width);
    put(h.depth_height);
    put(h.depth_shift);
    put(frames);
  }
  void frame(const Eigen::Matrix4f& pose, uint64_t ct, uint64_t dt, const std::vector<char>& color,
             const std::vector<char>& depth) {
    put_matrix(pose);
    put(ct);
    put(dt);
    put(uint64_t(color.size()));
    put(uint64_t(depth.size()));
    bytes.insert(bytes.end(), color.begin(), color.end());
    bytes.insert(bytes.end(), depth.begin(), depth.end());
  }
};

template <typename T>
std::vector<char> as_bytes(const std::vector<T>& v) {
  const char* p = reinterpret_cast<const char*>(v.data());
  return std::vector<char>(p, p + v.size() * sizeof(T));
}

// One error, naming the file and each of `parts`: from opening the scan or
// from reading any of its frames.
void expect_scan_error(const fs::path& scan, const std::vector<std::string>& parts) {
  try {
    const auto source = host::open_scan(scan);
    for (size_t i = 0; i < source->info().frame_count; ++i) source->read_frame(i);
    FAIL() << "expected a ScanError from " << scan;
  } catch (const host::ScanError& e) {
    for (const std::string& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------------ .sens

TEST(SensRoundTrip, EveryCompression) {
  const fs::path dir = fresh_dir("roundtrip");
  for (auto cc : {SensColorCompression::raw, SensColorCompression::png, SensColorCompression::jpeg}) {
    for (auto dc : {SensDepthCompression::raw, SensDepthCompression::zlib}) {
      SCOPED_TRACE(host::sens_compression_name(cc) + "/" + host::sens_compression_name(dc));
      const bool jpeg = cc == SensColorCompression::jpeg;
      const host::SensHeader h = small_header(64, 48, 64, 48, cc, dc);
      const fs::path file = write_sens(dir / "scan.sens", h, 3, jpeg);
      EXPECT_FALSE(fs::exists(dir / "scan.sens.partial"));

      const host::SensReader reader(file);
      ASSERT_EQ(reader.frame_count(), 3u);
      EXPECT_EQ(reader.imu_count(), 0u);
      EXPECT_EQ(reader.header().sensor_name, "test sensor");
      EXPECT_EQ(reader.header().color_compression, cc);
      EXPECT_EQ(reader.header().depth_compression, dc);
      EXPECT_EQ(reader.header().depth_intrinsic, h.depth_intrinsic);
      EXPECT_EQ(reader.header().color_intrinsic, h.color_intrinsic);
      EXPECT_EQ(reader.header().depth_shift, 1000.0f);
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(reader.frame(i).camera_to_world, pose_for(i).cast<float>());
        EXPECT_EQ(reader.frame(i).color_timestamp, uint64_t(1000 + i));
        EXPECT_EQ(reader.frame(i).depth_timestamp, uint64_t(2000 + i));
        const host::SensImages images = reader.read_frame(i);
        EXPECT_EQ(images.depth, depth_pattern(64, 48, i));  // depth is always exact
        const auto rgb = jpeg ? smooth_rgb(64, 48, i) : busy_rgb(64, 48, i);
        ASSERT_EQ(images.rgb.size(), rgb.size());
        if (!jpeg) {
          EXPECT_EQ(images.rgb, rgb);
        } else {
          int worst = 0;
          double sum = 0;
          for (size_t k = 0; k < rgb.size(); ++k) {
            const int d = std::abs(int(images.rgb[k]) - int(rgb[k]));
            worst = std::max(worst, d);
            sum += d;
          }
          EXPECT_LE(worst, 24);
          EXPECT_LE(sum / rgb.size(), 2.5);
        }
      }

      // Through the scan source: same size and intrinsics, so colour is the
      // decoded image repacked, bit for bit.
      const auto scan = host::open_scan(file);
      EXPECT_EQ(scan->info().layout, "sens file");
      EXPECT_EQ(scan->info().color_compression, host::sens_compression_name(cc));
      EXPECT_EQ(scan->info().depth_compression, host::sens_compression_name(dc));
      EXPECT_FLOAT_EQ(scan->info().depth_unit, 0.001f);
      const host::Frame f = scan->read_frame(1);
      EXPECT_EQ(f.index, 1u);
      EXPECT_EQ(f.width, 64u);
      EXPECT_EQ(f.depth, depth_pattern(64, 48, 1));
      EXPECT_EQ(f.rgba, engine::pack_rgba(reader.read_frame(1).rgb.data(), 64 * 48));
      EXPECT_FLOAT_EQ(f.intrinsics.fx, 60.0f);
      EXPECT_FLOAT_EQ(f.intrinsics.cx, 31.5f);
      EXPECT_TRUE(f.pose_valid);
      EXPECT_TRUE(f.labels.empty());
      EXPECT_EQ(f.label_width, 0u);
    }
  }
  fs::remove_all(dir);
}

TEST(SensRoundTrip, WriterBytesFollowTheFormat) {
  const fs::path dir = fresh_dir("layout");
  host::SensHeader h = small_header(8, 6, 4, 3, SensColorCompression::raw, SensDepthCompression::raw);
  h.color_extrinsic(0, 3) = 0.05f;
  SensBytes expected;
  expected.header(h, 2);
  host::SensWriter writer(dir / "a.sens", h);
  for (int i = 0; i < 2; ++i) {
    const auto rgb = busy_rgb(8, 6, i);
    const auto depth = depth_pattern(4, 3, i);
    writer.add_frame(rgb, depth, pose_for(i), 7 + i, 9 + i);
    expected.frame(pose_for(i).cast<float>(), 7 + i, 9 + i, as_bytes(rgb), as_bytes(depth));
  }
  writer.finish();
  expected.put(uint64_t(0));  // IMU count
  EXPECT_EQ(read_bytes(dir / "a.sens"), expected.bytes);
  fs::remove_all(dir);
}

TEST(SensRoundTrip, UnfinishedWriterLeavesNoFile) {
  const fs::path dir = fresh_dir("unfinished");
  {
    const host::SensHeader h = small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::zlib);
    host::SensWriter writer(dir / "a.sens", h);
    writer.add_frame(busy_rgb(64, 48, 0), depth_pattern(64, 48, 0), pose_for(0));
    EXPECT_THROW(writer.add_frame(busy_rgb(32, 48, 0), depth_pattern(64, 48, 0), pose_for(0)), std::invalid_argument);
  }
  EXPECT_FALSE(fs::exists(dir / "a.sens"));
  EXPECT_FALSE(fs::exists(dir / "a.sens.partial"));
  fs::remove_all(dir);
}

// Colour at twice the depth resolution, same field of view: depth pixel
// (u, v) sees colour pixel (2u + 0.5, 2v + 0.5). The colour image is a
// linear ramp (R = x, G = 2y), so the bilinear sample is known exactly.
TEST(SensSource, RegistersColorToDepth) {
  const fs::path dir = fresh_dir("register");
  std::vector<uint8_t> ramp(128 * 96 * 3);
  for (uint32_t y = 0; y < 96; ++y) {
    for (uint32_t x = 0; x < 128; ++x) {
      uint8_t* p = &ramp[(y * 128 + x) * 3];
      p[0] = static_cast<uint8_t>(x);
      p[1] = static_cast<uint8_t>(2 * y);
      p[2] = 77;
    }
  }
  // A flat wall 2 m away, with no depth in column 40.
  std::vector<uint16_t> depth(64 * 48, 2000);
  for (uint32_t y = 0; y < 48; ++y) depth[y * 64 + 40] = 0;

  for (const double shift : {0.0, 0.1}) {
    SCOPED_TRACE("colour camera " + std::to_string(shift) + " m to the right");
    host::SensHeader h = small_header(128, 96, 64, 48, SensColorCompression::raw, SensDepthCompression::zlib);
    h.color_extrinsic(0, 3) = static_cast<float>(shift);
    {
      host::SensWriter writer(dir / "r.sens", h);
      writer.add_frame(ramp, depth, Eigen::Matrix4d::Identity());
      writer.finish();
    }
    const auto scan = host::open_scan(dir / "r.sens");
    EXPECT_EQ(scan->info().color_width, 128u);
    ASSERT_TRUE(scan->info().color_intrinsics.has_value());
    EXPECT_FLOAT_EQ(scan->info().color_intrinsics->fx, 120.0f);
    const host::Frame f = scan->read_frame(0);
    ASSERT_EQ(f.rgba.size(), 64u * 48u);
    for (uint32_t v = 0; v < 48; ++v) {
      for (uint32_t u = 0; u < 64; ++u) {
        const uint32_t px = f.rgba[v * 64 + u];
        // With depth the point moves by fx_colour * shift / z = 120 * shift / 2
        // pixels; without depth only the intrinsics map the ray.
        const double uc = 2.0 * u + 0.5 - (u == 40 ? 0.0 : 60.0 * shift);
        const double r = std::clamp(uc, 0.0, 127.0);
        ASSERT_NEAR(double(px & 0xFF), r, 0.51) << "u " << u << " v " << v;
        ASSERT_EQ((px >> 8) & 0xFF, 4 * v + 1) << "u " << u << " v " << v;
        ASSERT_EQ((px >> 16) & 0xFF, 77u);
        ASSERT_EQ(px >> 24, 0xFFu);
      }
    }
  }
  fs::remove_all(dir);
}

TEST(SensSource, InvalidPosesAreCountedAndFlagged) {
  const fs::path dir = fresh_dir("badpose");
  const host::SensHeader h = small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::zlib);
  write_sens(dir / "p.sens", h, 5, false, {2, 3});  // -inf in frame 2, NaN in frame 3
  const auto scan = host::open_scan(dir / "p.sens");
  EXPECT_EQ(scan->info().invalid_pose_count, 2u);
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(scan->read_frame(i).pose_valid, i != 2 && i != 3) << i;
  fs::remove_all(dir);
}

// Poses that are not rigid within camera_checks.h's tolerance (issue 21:
// fused as if rigid) are invalid poses, each with its reason; poses off by
// float32 or six-digit rounding are not.
TEST(CameraChecks, PosesMustBeRigid) {
  Eigen::Matrix4d rotated = Eigen::Matrix4d::Identity();
  rotated.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  rotated.topRightCorner<3, 1>() = Eigen::Vector3d(1.5, -2, 0.25);
  EXPECT_EQ(host::why_not_rigid(rotated, host::kMaxPoseTranslation), "");
  EXPECT_TRUE(host::is_usable_pose(rotated.cast<float>().cast<double>()));
  Eigen::Matrix4d rounded = rotated;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rounded(r, c) = std::round(rotated(r, c) * 1e6) / 1e6;
  }
  EXPECT_TRUE(host::is_usable_pose(rounded));

  struct Case {
    const char* name;
    Eigen::Matrix4d pose;
    const char* why;
  };
  Eigen::Matrix4d scaled = rotated, mirrored = rotated, projective = rotated, far = rotated, lost = rotated;
  scaled.topLeftCorner<3, 3>() *= 1.1;
  mirrored.col(0) *= -1.0;
  projective(3, 2) = 0.5;
  far(0, 3) = 3.4e38;
  lost(1, 1) = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Case> cases = {
      {"zeros", Eigen::Matrix4d::Zero(), "last row is not 0 0 0 1"},
      {"zero rotation", Eigen::Matrix4d(Eigen::Vector4d(0, 0, 0, 1).asDiagonal()), "not a rotation"},
      {"scaled", scaled, "not a rotation (R^T R differs from the identity by 0.21"},
      {"mirrored", mirrored, "mirrored (det R = -1)"},
      {"projective", projective, "last row is not 0 0 0 1"},
      {"far", far, "translation of 3.4e+38 m is past 1e+06 m"},
      {"lost", lost, "holds inf or NaN"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_FALSE(host::is_usable_pose(c.pose));
    EXPECT_NE(host::why_not_rigid(c.pose, host::kMaxPoseTranslation).find(c.why), std::string::npos)
        << host::why_not_rigid(c.pose, host::kMaxPoseTranslation);
  }

  // In a .sens: counted at open and flagged per frame, like lost tracking.
  const fs::path dir = fresh_dir("rigid");
  const host::SensHeader h = small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::zlib);
  {
    host::SensWriter writer(dir / "r.sens", h, 95);
    const std::vector<Eigen::Matrix4d> poses = {rotated, scaled, mirrored, projective, far, Eigen::Matrix4d::Zero()};
    for (size_t i = 0; i < poses.size(); ++i) {
      writer.add_frame(busy_rgb(64, 48, int(i)), depth_pattern(64, 48, int(i)), poses[i]);
    }
    writer.finish();
  }
  const auto scan = host::open_scan(dir / "r.sens");
  EXPECT_EQ(scan->info().invalid_pose_count, 5u);
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(scan->read_frame(i).pose_valid, i == 0) << i;
  fs::remove_all(dir);
}

// The .sens header's numbers: a depth shift outside 1 .. 100000 (issue 21:
// 1e-30 and 1e30 gave "0 vertices", exit 0), extrinsics that are not rigid
// or lie 3.4e38 m apart, intrinsics that do not fit the image (cy = -1e6
// made fusion's rays cross more blocks than a walk takes).
TEST(SensErrors, HeaderNumbersOutOfRange) {
  const fs::path dir = fresh_dir("header-numbers");
  const fs::path file = dir / "h.sens";
  auto expect_header_error = [&](const host::SensHeader& h, const std::vector<std::string>& parts) {
    write_sens(file, h, 1);
    std::vector<std::string> all = {file.string()};
    all.insert(all.end(), parts.begin(), parts.end());
    expect_scan_error(file, all);
  };
  const host::SensHeader good = small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::zlib);
  for (const float shift : {1e-30f, 1e30f, 0.5f, 2e5f}) {
    host::SensHeader h = good;
    h.depth_shift = shift;
    std::ostringstream text;
    text.precision(6);
    text << shift;
    expect_header_error(h, {"depth shift " + text.str() + " (depth units per metre) is outside 1 .. 100000"});
  }
  for (const float shift : {1.0f, 1000.0f, 5000.0f, 1e5f}) {
    host::SensHeader h = good;
    h.depth_shift = shift;
    write_sens(file, h, 1);
    EXPECT_NO_THROW(host::open_scan(file)) << shift;
  }

  host::SensHeader h = good;
  h.depth_extrinsic(0, 3) = 3.4e38f;
  expect_header_error(h, {"depth extrinsic: not a rigid 4x4 transform", "translation of 3.4e+38 m is past 10 m"});
  h = good;
  h.color_extrinsic.topLeftCorner<3, 3>() *= 2.0f;
  expect_header_error(h, {"colour extrinsic: not a rigid 4x4 transform", "not a rotation"});
  h = good;
  h.color_extrinsic(0, 0) = -1.0f;
  expect_header_error(h, {"colour extrinsic", "mirrored"});

  h = good;
  h.depth_intrinsic(1, 2) = -1e6f;
  expect_header_error(h, {"depth intrinsic: principal point (31.5, -1e+06) lies outside the 64x48 image"});
  h = good;
  h.depth_intrinsic(0, 0) = h.depth_intrinsic(1, 1) = 5.0f;
  expect_header_error(h, {"depth intrinsic: the 64x48 image's corner rays lie 82.", "do the intrinsics belong"});
  h = good;
  h.color_intrinsic(0, 0) = 1e9f;
  expect_header_error(h, {"colour intrinsic: focal lengths fx 1e+09, fy 60 are implausible for a 64x48 image"});
  // A depth image of 1x19200 with the intrinsics of a 64x48 one: its
  // principal point lies outside it, and moved inside, its last rows lie
  // nearly 90 degrees off the axis.
  h = good;
  h.depth_width = 1;
  h.depth_height = 19200;
  expect_header_error(h, {"depth intrinsic: principal point (31.5, 23.5) lies outside the 1x19200 image"});
  h.depth_intrinsic(0, 2) = 0.0f;
  expect_header_error(h, {"depth intrinsic: the 1x19200 image's corner rays lie 89.8", "(at most 75)"});
  fs::remove_all(dir);
}

// ------------------------------------------------------ exported folders

void write_png(const fs::path& file, const cv::Mat& image) {
  fs::create_directories(file.parent_path());
  ASSERT_TRUE(cv::imwrite(file.string(), image)) << file;
}

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

std::string matrix_text(const Eigen::Matrix4d& m) {
  std::string s;
  char buf[64];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof(buf), "%.17g%s", m(r, c), c == 3 ? "\n" : " ");
      s += buf;
    }
  }
  return s;
}

std::vector<uint16_t> label_pattern(uint32_t w, uint32_t h, int frame, uint16_t scale) {
  std::vector<uint16_t> l(size_t(w) * h);
  for (size_t i = 0; i < l.size(); ++i) l[i] = static_cast<uint16_t>(((i / 5) * 3 + frame * 7) % 40 * scale);
  return l;
}

cv::Mat mat16(std::vector<uint16_t>& v, int w, int h) { return cv::Mat(h, w, CV_16UC1, v.data()); }

// ScanNet's export layout: colour 128x96 JPEG beside depth 64x48, frames
// numbered 0, 2, 10, 11 (a gap, and 10 sorting after 2).
const std::vector<int> kExportFrames = {0, 2, 10, 11};

fs::path write_export(const std::string& name) {
  const fs::path dir = fresh_dir(name) / "scene0042_00";
  for (int n : kExportFrames) {
    const auto rgb = smooth_rgb(128, 96, n % 5);
    cv::Mat bgr;
    cv::cvtColor(cv::Mat(96, 128, CV_8UC3, const_cast<uint8_t*>(rgb.data())), bgr, cv::COLOR_RGB2BGR);
    fs::create_directories(dir / "color");
    EXPECT_TRUE(cv::imwrite((dir / "color" / (std::to_string(n) + ".jpg")).string(), bgr,
                            {cv::IMWRITE_JPEG_QUALITY, 95}));
    auto depth = depth_pattern(64, 48, n);
    write_png(dir / "depth" / (std::to_string(n) + ".png"), mat16(depth, 64, 48));
    write_text(dir / "pose" / (std::to_string(n) + ".txt"), matrix_text(pose_for(n)));
  }
  Eigen::Matrix4d kd = pinhole4(60.0f, 60.0f, 31.5f, 23.5f).cast<double>();
  Eigen::Matrix4d kc = pinhole4(120.0f, 120.0f, 63.5f, 47.5f).cast<double>();
  write_text(dir / "intrinsic" / "intrinsic_depth.txt", matrix_text(kd));
  write_text(dir / "intrinsic" / "intrinsic_color.txt", matrix_text(kc));
  write_text(dir / "intrinsic" / "extrinsic_depth.txt", matrix_text(Eigen::Matrix4d::Identity()));
  return dir;
}

// Label images for frames 0 and 10 only (ScanNet labels a subset): 16-bit
// labels and 8-bit instances at colour resolution.
void write_label_folders(const fs::path& dir) {
  for (int n : {0, 10}) {
    auto labels = label_pattern(128, 96, n, 1000);
    write_png(dir / "label-filt" / (std::to_string(n) + ".png"), mat16(labels, 128, 96));
    auto inst = label_pattern(128, 96, n, 1);
    cv::Mat inst8;
    mat16(inst, 128, 96).convertTo(inst8, CV_8UC1);
    write_png(dir / "instance-filt" / (std::to_string(n) + ".png"), inst8);
  }
}

// Moves <kind>/ into <scene>_2d-<kind>.zip as ScanNet ships it; `stored`
// keeps the PNG bytes uncompressed, so a test can find and damage them.
void zip_folder(const fs::path& dir, const std::string& kind, bool stored = false) {
  const fs::path zip_path = dir / (dir.filename().string() + "_2d-" + kind + ".zip");
  zipFile zf = zipOpen64(zip_path.c_str(), APPEND_STATUS_CREATE);
  ASSERT_NE(zf, nullptr);
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir / kind)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    const std::vector<char> bytes = read_bytes(f);
    const std::string name = kind + "/" + f.filename().string();
    zip_fileinfo info{};
    ASSERT_EQ(zipOpenNewFileInZip64(zf, name.c_str(), &info, nullptr, 0, nullptr, 0, nullptr, stored ? 0 : Z_DEFLATED,
                                    stored ? 0 : Z_DEFAULT_COMPRESSION, 0),
              ZIP_OK);
    ASSERT_EQ(zipWriteInFileInZip(zf, bytes.data(), static_cast<unsigned>(bytes.size())), ZIP_OK);
    ASSERT_EQ(zipCloseFileInZip(zf), ZIP_OK);
  }
  ASSERT_EQ(zipClose(zf, nullptr), ZIP_OK);
  fs::remove_all(dir / kind);
}

void expect_labels_read_back(const host::ScanSource& scan) {
  EXPECT_TRUE(scan.info().has_labels);
  EXPECT_TRUE(scan.info().has_instances);
  EXPECT_EQ(scan.info().labelled_frame_count, 2u);
  for (size_t i = 0; i < kExportFrames.size(); ++i) {
    const int n = kExportFrames[i];
    const host::Frame f = scan.read_frame(i);
    if (n == 0 || n == 10) {
      EXPECT_EQ(f.label_width, 128u);
      EXPECT_EQ(f.label_height, 96u);
      EXPECT_EQ(f.labels, label_pattern(128, 96, n, 1000)) << n;
      EXPECT_EQ(f.instances, label_pattern(128, 96, n, 1)) << n;
    } else {
      EXPECT_TRUE(f.labels.empty()) << n;
      EXPECT_TRUE(f.instances.empty()) << n;
      EXPECT_EQ(f.label_width, 0u);
    }
  }
}

TEST(ScanNetExport, ReadsBack) {
  const fs::path dir = write_export("export");
  const auto scan = host::open_scan(dir);
  const host::ScanInfo& info = scan->info();
  EXPECT_EQ(info.layout, "scannet export");
  EXPECT_EQ(info.frame_count, 4u);
  EXPECT_EQ(info.depth_width, 64u);
  EXPECT_EQ(info.depth_height, 48u);
  EXPECT_EQ(info.color_width, 128u);
  EXPECT_EQ(info.color_height, 96u);
  EXPECT_FLOAT_EQ(info.depth_intrinsics.fx, 60.0f);
  ASSERT_TRUE(info.color_intrinsics.has_value());
  EXPECT_FLOAT_EQ(info.color_intrinsics->cx, 63.5f);
  EXPECT_FALSE(info.has_labels);
  EXPECT_EQ(info.invalid_pose_count, 0u);
  for (size_t i = 0; i < kExportFrames.size(); ++i) {
    const host::Frame f = scan->read_frame(i);
    const int n = kExportFrames[i];
    EXPECT_EQ(f.index, uint32_t(n));
    EXPECT_EQ(f.depth, depth_pattern(64, 48, n));
    EXPECT_EQ(f.camera_to_world, pose_for(n));
    EXPECT_FLOAT_EQ(f.depth_unit, 0.001f);
    // Registered colour: depth pixel (u, v) samples colour (2u + 0.5, 2v + 0.5)
    // of a ramp R = x * 255 / 127; JPEG adds a few levels.
    ASSERT_EQ(f.rgba.size(), 64u * 48u);
    for (uint32_t v = 0; v < 48; v += 5) {
      for (uint32_t u = 0; u < 64; u += 3) {
        EXPECT_NEAR(double(f.rgba[v * 64 + u] & 0xFF), (2.0 * u + 0.5) * 255.0 / 127.0, 6.0) << u << "," << v;
      }
    }
    EXPECT_TRUE(f.labels.empty());
  }
  fs::remove_all(dir.parent_path());
}

// A frame read without its annotations, or with the labels alone (what a
// reconstruction asks for when its segmenter reads no more), is the same
// but for the images left out.
void expect_annotations_skipped(host::ScanSource& scan, size_t i) {
  const host::Frame with = scan.read_frame(i);
  ASSERT_FALSE(with.labels.empty());
  scan.set_read_annotations(true, false);
  const host::Frame labels_only = scan.read_frame(i);
  EXPECT_EQ(labels_only.labels, with.labels);
  EXPECT_EQ(labels_only.label_width, with.label_width);
  EXPECT_TRUE(labels_only.instances.empty());
  scan.set_read_annotations(false, false);
  const host::Frame without = scan.read_frame(i);
  scan.set_read_annotations(true, true);
  EXPECT_TRUE(without.labels.empty());
  EXPECT_TRUE(without.instances.empty());
  EXPECT_EQ(without.label_width, 0u);
  EXPECT_EQ(without.depth, with.depth);
  EXPECT_EQ(without.rgba, with.rgba);
  EXPECT_TRUE(scan.info().has_labels);  // the scan still says it has them
}

TEST(ScanNetExport, LabelFolders) {
  const fs::path dir = write_export("labelfolders");
  write_label_folders(dir);
  const auto scan = host::open_scan(dir);
  expect_labels_read_back(*scan);
  expect_annotations_skipped(*scan, 0);
  fs::remove_all(dir.parent_path());
}

TEST(ScanNetExport, LabelZips) {
  const fs::path dir = write_export("labelzips");
  write_label_folders(dir);
  zip_folder(dir, "label-filt");
  zip_folder(dir, "instance-filt");
  ASSERT_TRUE(fs::exists(dir / "scene0042_00_2d-label-filt.zip"));
  ASSERT_FALSE(fs::exists(dir / "label-filt"));
  const auto scan = host::open_scan(dir);
  expect_labels_read_back(*scan);
  // Archives are read from several threads at once by the prefetcher.
  std::vector<std::thread> threads;
  std::atomic<int> good{0};
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int k = 0; k < 8; ++k) good += scan->read_frame(2).labels == label_pattern(128, 96, 10, 1000);
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(good.load(), 32);
  fs::remove_all(dir.parent_path());
}

// Annotation images hold at most 4 x the larger of the depth (64x48) and
// colour (128x96) images' pixels, 49,152: an image at the budget is read,
// one past it refused from its PNG header, in a folder and in an archive,
// naming the file and its size, while the scan's other frames still read.
TEST(ScanNetExport, AnnotationImagesPastThePixelBudgetAreRefused) {
  for (const bool zipped : {false, true}) {
    const fs::path dir = write_export(zipped ? "pixelbudgetzip" : "pixelbudget");
    write_label_folders(dir);
    std::vector<uint16_t> at_budget(256 * 192, 1000), over(512 * 512, 1000);
    write_png(dir / "label-filt" / "2.png", mat16(at_budget, 256, 192));
    write_png(dir / "label-filt" / "11.png", mat16(over, 512, 512));
    if (zipped) zip_folder(dir, "label-filt");
    const auto scan = host::open_scan(dir);
    EXPECT_EQ(host::PixelBudget::for_annotations(scan->info()).pixels(), 49152u);
    EXPECT_EQ(scan->read_frame(0).labels, label_pattern(128, 96, 0, 1000));
    const host::Frame f = scan->read_frame(1);  // frame 2: at the budget
    EXPECT_EQ(f.label_width, 256u);
    EXPECT_EQ(f.labels, at_budget);
    try {
      scan->read_frame(3);  // frame 11
      FAIL() << "expected a ScanError";
    } catch (const host::ScanError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("label-filt/11.png: 512x512 pixels, over the annotation pixel budget of 49152 (4 x the "
                          "scan's 128x96 colour image)"),
                std::string::npos)
          << what;
      if (zipped) {
        EXPECT_NE(what.find("_2d-label-filt.zip"), std::string::npos) << what;
      }
    }
    fs::remove_all(dir.parent_path());
  }
}

TEST(PixelBudget, ReadsThePngHeaderOnly) {
  std::vector<uint16_t> pixels(300 * 7, 5);
  std::vector<uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", mat16(pixels, 300, 7), png));
  const std::optional<host::ImageSize> size = host::png_size(png);
  ASSERT_TRUE(size);
  EXPECT_EQ(size->width, 300u);
  EXPECT_EQ(size->height, 7u);
  // Only the first 24 bytes are needed; fewer, or another format, give nothing.
  EXPECT_TRUE(host::png_size(std::span<const uint8_t>(png.data(), 24)));
  EXPECT_FALSE(host::png_size(std::span<const uint8_t>(png.data(), 23)));
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)), jpeg));
  EXPECT_FALSE(host::png_size(jpeg));
  EXPECT_FALSE(host::png_file_size("/nonexistent/image.png"));
  // No budget passes every size; a budget names its basis when it refuses.
  EXPECT_NO_THROW(host::PixelBudget().check("x.png", {100000, 100000}));
  const host::PixelBudget budget(100, "a test's budget");
  EXPECT_NO_THROW(budget.check("x.png", {10, 10}));
  try {
    budget.check("x.png", {11, 10});
    FAIL() << "expected a ScanError";
  } catch (const host::ScanError& e) {
    EXPECT_NE(std::string(e.what()).find("x.png: 11x10 pixels, over the annotation pixel budget of 100 (a test's budget)"),
              std::string::npos)
        << e.what();
  }
}

TEST(ScanNetExport, InvalidPosesAreCounted) {
  const fs::path dir = write_export("exportpose");
  write_text(dir / "pose" / "2.txt", "-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n");
  write_text(dir / "pose" / "11.txt", "nan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  const auto scan = host::open_scan(dir);
  EXPECT_EQ(scan->info().invalid_pose_count, 2u);
  EXPECT_TRUE(scan->read_frame(0).pose_valid);
  EXPECT_FALSE(scan->read_frame(1).pose_valid);
  EXPECT_TRUE(scan->read_frame(2).pose_valid);
  EXPECT_FALSE(scan->read_frame(3).pose_valid);
  // Poses that are not rigid count the same: all zeros, scaled.
  write_text(dir / "pose" / "0.txt", "0 0 0 0\n0 0 0 0\n0 0 0 0\n0 0 0 0\n");
  write_text(dir / "pose" / "10.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
  const auto broken = host::open_scan(dir);
  EXPECT_EQ(broken->info().invalid_pose_count, 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_FALSE(broken->read_frame(i).pose_valid) << i;
  fs::remove_all(dir.parent_path());
}

// The intrinsic/ folder's numbers, checked against the images they belong
// to: one error naming the file.
TEST(ExportErrors, CameraNumbersOutOfRange) {
  const fs::path dir = write_export("camera-numbers");
  const fs::path kd = dir / "intrinsic" / "intrinsic_depth.txt", kc = dir / "intrinsic" / "intrinsic_color.txt";
  const fs::path ed = dir / "intrinsic" / "extrinsic_depth.txt", ec = dir / "intrinsic" / "extrinsic_color.txt";
  const std::string good_depth = matrix_text(pinhole4(60.0f, 60.0f, 31.5f, 23.5f).cast<double>());
  write_text(kd, matrix_text(pinhole4(60.0f, 60.0f, 31.5f, -1e6f).cast<double>()));
  expect_scan_error(dir, {kd.string(), "principal point (31.5, -1e+06) lies outside the 64x48 image"});
  write_text(kd, good_depth);
  write_text(kc, matrix_text(pinhole4(120.0f, 120.0f, 200.0f, 47.5f).cast<double>()));
  expect_scan_error(dir, {kc.string(), "principal point (200, 47.5) lies outside the 128x96 image"});
  write_text(kc, matrix_text(pinhole4(8.0f, 8.0f, 63.5f, 47.5f).cast<double>()));
  expect_scan_error(dir, {kc.string(), "corner rays lie 84.", "do the intrinsics belong to this image size?"});
  write_text(kc, matrix_text(pinhole4(120.0f, 120.0f, 63.5f, 47.5f).cast<double>()));
  Eigen::Matrix4d far = Eigen::Matrix4d::Identity();
  far(2, 3) = 3.4e38;
  write_text(ec, matrix_text(far));
  expect_scan_error(dir, {ec.string(), "not a rigid 4x4 transform", "3.4e+38 m is past 10 m"});
  write_text(ec, "0 0 0 0\n0 0 0 0\n0 0 0 0\n0 0 0 1\n");
  expect_scan_error(dir, {ec.string(), "not a rigid 4x4 transform", "not a rotation"});
  write_text(ec, matrix_text(Eigen::Matrix4d::Identity()));
  write_text(ed, "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0.5 1\n");
  expect_scan_error(dir, {ed.string(), "last row is not 0 0 0 1"});
  write_text(ed, matrix_text(Eigen::Matrix4d::Identity()));
  EXPECT_NO_THROW(host::open_scan(dir));
  fs::remove_all(dir.parent_path());
}

// ------------------------------------------------------- layout detection

TEST(ScanLayout, DetectsEachLayout) {
  const fs::path root = fresh_dir("layouts");
  const host::SensHeader h = small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::zlib);
  // <name>/<name>.sens, with the label zips beside it.
  fs::create_directories(root / "scene0001_00");
  write_sens(root / "scene0001_00" / "scene0001_00.sens", h, 3);
  fs::create_directories(root / "scene0001_00" / "label-filt");
  auto labels = label_pattern(32, 24, 1, 1);
  write_png(root / "scene0001_00" / "label-filt" / "1.png", mat16(labels, 32, 24));
  zip_folder(root / "scene0001_00", "label-filt");
  {
    const auto scan = host::open_scan(root / "scene0001_00");
    EXPECT_EQ(scan->info().layout, "scannet scene");
    EXPECT_TRUE(scan->info().has_labels);
    EXPECT_FALSE(scan->info().has_instances);
    EXPECT_EQ(scan->read_frame(1).labels, labels);
    EXPECT_TRUE(scan->read_frame(0).labels.empty());
    expect_annotations_skipped(*scan, 1);
    // The file itself, given directly, finds the same labels beside it.
    const auto file = host::open_scan(root / "scene0001_00" / "scene0001_00.sens");
    EXPECT_EQ(file->info().layout, "sens file");
    EXPECT_TRUE(file->info().has_labels);
  }
  // A folder with exactly one .sens of another name.
  fs::create_directories(root / "other");
  write_sens(root / "other" / "capture.sens", h, 2);
  EXPECT_EQ(host::open_scan(root / "other")->info().layout, "scannet scene");
  EXPECT_EQ(host::open_scan(root / "other")->info().frame_count, 2u);
  // Two .sens, neither named after the folder: which one is not guessed.
  write_sens(root / "other" / "capture2.sens", h, 2);
  expect_scan_error(root / "other", {"other", "2 .sens files"});
  // The frame-NNNNNN layout.
  const auto camera = simulation::PinholeCamera::with_fov(64, 48, 60.0);
  simulation::RgbdFrame frame;
  frame.width = 64;
  frame.height = 48;
  frame.depth_mm = depth_pattern(64, 48, 0);
  frame.rgb = busy_rgb(64, 48, 0);
  simulation::write_frame_folder(root / "frames", camera, {frame});
  EXPECT_EQ(host::open_scan(root / "frames")->info().layout, "frame folder");
  EXPECT_EQ(host::open_scan(root / "frames")->info().color_width, 64u);
  // Nothing recognisable: one error listing what was looked for.
  fs::create_directories(root / "empty" / "color");
  expect_scan_error(root / "empty", {(root / "empty").string(), ".sens", "color/, depth/, pose/ and intrinsic/",
                                     "found only color/", "frame-NNNNNN"});
  expect_scan_error(root / "frames" / "intrinsics.K.txt", {"intrinsics.K.txt", ".sens"});
  fs::remove_all(root);
}

TEST(FrameSelection, SelectsPositionsOfNewSources) {
  const fs::path dir = write_export("selection");
  const auto scan = host::open_scan(dir);
  const auto positions = host::FrameSelection::parse("1::2").positions(scan->info().frame_count);
  ASSERT_EQ(positions, (std::vector<size_t>{1, 3}));
  EXPECT_EQ(scan->read_frame(positions[0]).index, 2u);
  EXPECT_EQ(scan->read_frame(positions[1]).index, 11u);

  const host::SensHeader h = small_header(64, 48, 64, 48, SensColorCompression::raw, SensDepthCompression::raw);
  write_sens(dir / "s.sens", h, 5);
  const auto sens = host::open_scan(dir / "s.sens");
  const auto every_other = host::FrameSelection::parse("::2").positions(sens->info().frame_count);
  ASSERT_EQ(every_other, (std::vector<size_t>{0, 2, 4}));
  for (size_t p : every_other) EXPECT_EQ(sens->read_frame(p).depth, depth_pattern(64, 48, int(p)));
  fs::remove_all(dir.parent_path());
}

// ------------------------------------------------------- frame prefetcher

// A scan of `frames` tiny frames that cost nothing to decode.
class TinySource : public host::ScanSource {
 public:
  explicit TinySource(size_t frames) { info_.frame_count = frames; }
  const host::ScanInfo& info() const override { return info_; }
  host::Frame read_frame(size_t i) const override {
    host::Frame f;
    f.index = static_cast<uint32_t>(i);
    return f;
  }

 private:
  host::ScanInfo info_;
};

// Decoding threads the system refuses to start (here: an address space
// with room for a few thread stacks) are one error saying so, after the
// threads already started are stopped; they used to be std::terminate
// (issue 21: --decode-threads 1e12 aborted, exit 134).
TEST(FramePrefetcherDeathTest, ThreadsThatCannotStartAreAnError) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  auto run = [] {
    std::ifstream status("/proc/self/status");
    uint64_t vm_kib = 0;
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("VmSize:", 0) == 0) vm_kib = std::stoull(line.substr(7));
    }
    // Room for about four 8 MiB thread stacks beyond what is mapped now.
    const rlim_t limit = (vm_kib << 10) + (uint64_t(36) << 20);
    const rlimit as{limit, limit};
    if (vm_kib == 0 || setrlimit(RLIMIT_AS, &as) != 0) std::_Exit(2);
    const TinySource source(100);
    std::vector<size_t> positions(100);
    for (size_t i = 0; i < positions.size(); ++i) positions[i] = i;
    try {
      // Depth 1: the threads that start wait for room, so none ends (and
      // gives its stack back) before the last one is asked for.
      host::FramePrefetcher prefetcher(source, positions, 64, 1);
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      const bool named = what.find("cannot start frame decoding thread ") == 0 &&
                         what.find(" of 64 (") != std::string::npos && what.find("--decode-threads") != std::string::npos &&
                         what.find("thread 1 of") == std::string::npos;
      std::fprintf(stderr, "%s\n", what.c_str());
      std::_Exit(named ? 3 : 4);
    }
    std::_Exit(5);
  };
  EXPECT_EXIT(run(), testing::ExitedWithCode(3), "cannot start frame decoding thread [0-9]+ of 64");
}

// ------------------------------------------------------- semfuse info

std::string run_info(const std::vector<std::string>& args) {
  std::vector<std::string> storage = {"semfuse", "info"};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  testing::internal::CaptureStdout();
  const int rc = host::run_semfuse(static_cast<int>(argv.size()), argv.data());
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 0);
  return out;
}

TEST(InfoCommand, DescribesASens) {
  const fs::path dir = fresh_dir("info");
  host::SensHeader h = small_header(128, 96, 64, 48, SensColorCompression::jpeg, SensDepthCompression::zlib);
  h.depth_shift = 5000.0f;
  write_sens(dir / "i.sens", h, 4, true, {1});
  const nlohmann::json j = nlohmann::json::parse(run_info({(dir / "i.sens").string(), "--json"}));
  EXPECT_EQ(j["layout"], "sens file");
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["depth"]["width"], 64);
  EXPECT_EQ(j["depth"]["height"], 48);
  EXPECT_EQ(j["depth"]["shift"], 5000.0);
  EXPECT_EQ(j["depth"]["compression"], "zlib");
  EXPECT_EQ(j["depth"]["intrinsics"]["fx"], 60.0);
  EXPECT_EQ(j["color"]["width"], 128);
  EXPECT_EQ(j["color"]["compression"], "jpeg");
  EXPECT_EQ(j["color"]["intrinsics"]["fx"], 120.0);
  EXPECT_EQ(j["sensor"], "test sensor");
  EXPECT_EQ(j["invalid_poses"], 1);
  EXPECT_EQ(j["labels"]["label_images"], false);

  const std::string text = run_info({(dir / "i.sens").string()});
  for (const char* part : {"sens file", "frames          4", "64x48", "128x96", "5000", "jpeg", "zlib",
                           "invalid poses   1", "2D labels       none"}) {
    EXPECT_NE(text.find(part), std::string::npos) << part << " in\n" << text;
  }
  EXPECT_NE(run_info({"--help"}).find("usage: semfuse info"), std::string::npos);
  fs::remove_all(dir);
}

// ------------------------------------------------------- bad .sens input

struct GoodSens {
  fs::path file;
  std::vector<char> bytes;
  std::vector<host::SensFrameRecord> frames;
  size_t header_end = 0;  // where frame 0's fixed part starts
};

GoodSens good_sens(const fs::path& dir, SensColorCompression cc, SensDepthCompression dc) {
  GoodSens g;
  g.file = dir / "bad.sens";
  write_sens(g.file, small_header(64, 48, 64, 48, cc, dc), 3);
  g.bytes = read_bytes(g.file);
  const host::SensReader reader(g.file);
  for (size_t i = 0; i < reader.frame_count(); ++i) g.frames.push_back(reader.frame(i));
  g.header_end = g.frames[0].color_offset - 96;
  return g;
}

// Offset of the int32 colour compression field: version, name length, name,
// four 4x4 float matrices.
size_t compression_offset(const host::SensHeader& h) { return 4 + 8 + h.sensor_name.size() + 4 * 64; }

TEST(SensErrors, TruncatedInHeader) {
  const fs::path dir = fresh_dir("cut-header");
  GoodSens g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
  g.bytes.resize(150);
  write_bytes(g.file, g.bytes);
  expect_scan_error(g.file, {g.file.string(), "truncated header"});
  fs::remove_all(dir);
}

TEST(SensErrors, TruncatedInFrameTable) {
  const fs::path dir = fresh_dir("cut-table");
  GoodSens g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
  g.bytes.resize(g.frames[2].color_offset - 40);  // inside frame 2's pose and byte counts
  write_bytes(g.file, g.bytes);
  expect_scan_error(g.file, {g.file.string(), "frame 2", "truncated"});
  fs::remove_all(dir);
}

TEST(SensErrors, TruncatedInPayload) {
  const fs::path dir = fresh_dir("cut-payload");
  GoodSens g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
  g.bytes.resize(g.frames[1].color_offset + g.frames[1].color_bytes + 5);  // inside frame 1's depth bytes
  write_bytes(g.file, g.bytes);
  expect_scan_error(g.file, {g.file.string(), "frame 1", "truncated"});
  // Cut after the last frame: the IMU count is missing.
  g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
  g.bytes.resize(g.bytes.size() - 8);
  write_bytes(g.file, g.bytes);
  expect_scan_error(g.file, {g.file.string(), "truncated", "IMU"});
  fs::remove_all(dir);
}

TEST(SensErrors, WrongVersion) {
  const fs::path dir = fresh_dir("version");
  GoodSens g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
  const uint32_t three = 3;
  std::memcpy(g.bytes.data(), &three, 4);
  write_bytes(g.file, g.bytes);
  expect_scan_error(g.file, {g.file.string(), "version 3", "expected version 4"});
  fs::remove_all(dir);
}

TEST(SensErrors, UnknownCompression) {
  const fs::path dir = fresh_dir("compression");
  const host::SensHeader h = small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::zlib);
  for (const auto& [field, value, words] : {std::tuple{0, -1, "colour compression unknown"},
                                            std::tuple{1, 2, "depth compression occi"},
                                            std::tuple{1, -1, "depth compression unknown"},
                                            std::tuple{0, 9, "colour compression 9"}}) {
    GoodSens g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
    const int32_t v = value;
    std::memcpy(g.bytes.data() + compression_offset(h) + 4 * field, &v, 4);
    write_bytes(g.file, g.bytes);
    expect_scan_error(g.file, {g.file.string(), words, "not supported"});
  }
  fs::remove_all(dir);
}

TEST(SensErrors, AbsurdSizes) {
  const fs::path dir = fresh_dir("absurd");
  const host::SensHeader h = small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::zlib);
  GoodSens g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
  const uint32_t huge = 1u << 20;
  std::memcpy(g.bytes.data() + compression_offset(h) + 16, &huge, 4);  // depth width
  std::memcpy(g.bytes.data() + compression_offset(h) + 20, &huge, 4);  // depth height
  write_bytes(g.file, g.bytes);
  expect_scan_error(g.file, {g.file.string(), "depth size 1048576x1048576", "not plausible"});
  // A sensor name "longer" than the file.
  g = good_sens(dir, SensColorCompression::png, SensDepthCompression::zlib);
  const uint64_t long_name = uint64_t(1) << 40;
  std::memcpy(g.bytes.data() + 4, &long_name, 8);
  write_bytes(g.file, g.bytes);
  expect_scan_error(g.file, {g.file.string(), "sensor name"});
  fs::remove_all(dir);
}

// Overwrites frame 1's colour or depth bytes with a pattern no decoder takes.
void damage(GoodSens& g, bool color) {
  const auto& f = g.frames[1];
  const size_t start = color ? f.color_offset : f.color_offset + f.color_bytes;
  const size_t n = color ? f.color_bytes : f.depth_bytes;
  for (size_t k = 0; k < n; ++k) g.bytes[start + k] = static_cast<char>(0x5A ^ (k * 29));
  write_bytes(g.file, g.bytes);
}

TEST(SensErrors, CorruptJpeg) {
  const fs::path dir = fresh_dir("jpeg");
  GoodSens g = good_sens(dir, SensColorCompression::jpeg, SensDepthCompression::zlib);
  damage(g, true);
  expect_scan_error(g.file, {g.file.string(), "frame 1", "JPEG", "does not decode"});
  fs::remove_all(dir);
}

TEST(SensErrors, CorruptPng) {
  const fs::path dir = fresh_dir("png");
  GoodSens g = good_sens(dir, SensColorCompression::png, SensDepthCompression::raw);
  damage(g, true);
  expect_scan_error(g.file, {g.file.string(), "frame 1", "PNG", "does not decode"});
  fs::remove_all(dir);
}

TEST(SensErrors, CorruptZlib) {
  const fs::path dir = fresh_dir("zlib");
  GoodSens g = good_sens(dir, SensColorCompression::raw, SensDepthCompression::zlib);
  damage(g, false);
  expect_scan_error(g.file, {g.file.string(), "frame 1", "corrupt zlib"});
  // Cut short inside the stream (byte count shrunk to match).
  g = good_sens(dir, SensColorCompression::raw, SensDepthCompression::zlib);
  SensBytes b;
  b.header(small_header(64, 48, 64, 48, SensColorCompression::raw, SensDepthCompression::zlib), 1);
  const std::vector<char> rgb = as_bytes(busy_rgb(64, 48, 0));
  const size_t depth_at = g.frames[0].color_offset + g.frames[0].color_bytes;
  const std::vector<char> half(g.bytes.begin() + depth_at, g.bytes.begin() + depth_at + g.frames[0].depth_bytes / 2);
  b.frame(Eigen::Matrix4f::Identity(), 0, 0, rgb, half);
  b.put(uint64_t(0));
  write_bytes(g.file, b.bytes);
  expect_scan_error(g.file, {g.file.string(), "frame 0", "corrupt zlib"});
  fs::remove_all(dir);
}

TEST(SensErrors, SizeMismatch) {
  const fs::path dir = fresh_dir("mismatch");
  const fs::path file = dir / "m.sens";
  const std::vector<char> rgb = as_bytes(busy_rgb(64, 48, 0));
  const auto small_depth = depth_pattern(32, 48, 0);  // half the pixels the header promises
  {
    SensBytes b;  // raw depth of the wrong byte count
    b.header(small_header(64, 48, 64, 48, SensColorCompression::raw, SensDepthCompression::raw), 1);
    b.frame(Eigen::Matrix4f::Identity(), 0, 0, rgb, as_bytes(small_depth));
    b.put(uint64_t(0));
    write_bytes(file, b.bytes);
    expect_scan_error(file, {file.string(), "frame 0", "raw depth holds 3072 bytes", "6144"});
  }
  for (const size_t pixels : {size_t(32 * 48), size_t(64 * 48 + 1)}) {
    SensBytes b;  // zlib depth inflating to fewer or more bytes
    b.header(small_header(64, 48, 64, 48, SensColorCompression::raw, SensDepthCompression::zlib), 1);
    std::vector<uint16_t> depth(pixels, 1234);
    std::vector<char> z(compressBound(depth.size() * 2));
    uLongf zn = z.size();
    ASSERT_EQ(compress(reinterpret_cast<Bytef*>(z.data()), &zn, reinterpret_cast<const Bytef*>(depth.data()),
                       depth.size() * 2),
              Z_OK);
    z.resize(zn);
    b.frame(Eigen::Matrix4f::Identity(), 0, 0, rgb, z);
    b.put(uint64_t(0));
    write_bytes(file, b.bytes);
    expect_scan_error(file, {file.string(), "frame 0", "zlib depth inflates to", "expected 64x48x2"});
  }
  {
    SensBytes b;  // raw colour of the wrong byte count
    b.header(small_header(64, 48, 64, 48, SensColorCompression::raw, SensDepthCompression::raw), 1);
    b.frame(Eigen::Matrix4f::Identity(), 0, 0, std::vector<char>(rgb.begin(), rgb.end() - 3),
            as_bytes(depth_pattern(64, 48, 0)));
    b.put(uint64_t(0));
    write_bytes(file, b.bytes);
    expect_scan_error(file, {file.string(), "frame 0", "raw colour holds"});
  }
  {
    // A PNG of another size than the header's.
    host::SensWriter w(file, small_header(32, 24, 64, 48, SensColorCompression::png, SensDepthCompression::raw));
    w.add_frame(busy_rgb(32, 24, 0), depth_pattern(64, 48, 0), Eigen::Matrix4d::Identity());
    w.finish();
    std::vector<char> bytes = read_bytes(file);
    const uint32_t wider = 40;
    std::memcpy(bytes.data() + compression_offset(small_header(1, 1, 1, 1, {}, {})) + 8, &wider, 4);  // colour width
    write_bytes(file, bytes);
    expect_scan_error(file, {file.string(), "frame 0", "colour PNG is 32x24", "40x24"});
  }
  fs::remove_all(dir);
}

// ------------------------------------------------------- bad folder input

TEST(ExportErrors, MissingColorFile) {
  const fs::path dir = write_export("nocolor");
  fs::remove(dir / "color" / "10.jpg");
  expect_scan_error(dir, {(dir / "color" / "10.jpg").string(), "missing colour", "frame 10"});
  fs::remove_all(dir.parent_path());
}

TEST(ExportErrors, MissingDepthFile) {
  const fs::path dir = write_export("nodepth");
  fs::remove(dir / "depth" / "2.png");
  expect_scan_error(dir, {(dir / "depth" / "2.png").string(), "missing depth", "frame 2"});
  fs::remove_all(dir.parent_path());
}

TEST(ExportErrors, MissingPoseFile) {
  const fs::path dir = write_export("nopose");
  fs::remove(dir / "pose" / "11.txt");
  expect_scan_error(dir, {(dir / "pose" / "11.txt").string(), "missing pose", "frame 11"});
  fs::remove_all(dir.parent_path());
}

TEST(ExportErrors, UnreadableIntrinsics) {
  const fs::path dir = write_export("intrinsics");
  const fs::path k = dir / "intrinsic" / "intrinsic_depth.txt";
  write_text(k, "60 0 31.5\n0 sixty 23.5\n0 0 1\n");
  expect_scan_error(dir, {k.string(), "'sixty' is not a number"});
  // A NUL byte in the token is written escaped, not cutting the message short.
  write_text(k, std::string("60 0 31.5\n0 six\0ty 23.5\n0 0 1\n", 30));
  expect_scan_error(dir, {k.string(), "'six\\x00ty' is not a number"});
  write_text(k, "60 0 31.5 0\n0 60 23.5 0\n");
  expect_scan_error(dir, {k.string(), "3x3 or 4x4"});
  write_text(k, "60 0.5 31.5\n0 60 23.5\n0 0 1\n");
  expect_scan_error(dir, {k.string(), "pinhole"});
  fs::remove(k);
  expect_scan_error(dir, {k.string(), "cannot open"});
  fs::remove_all(dir.parent_path());
}

TEST(ExportErrors, CorruptZip) {
  // Not a zip at all: found at open time.
  fs::path dir = write_export("badzip");
  write_text(dir / "scene0042_00_2d-label-filt.zip", "PK this is no archive");
  expect_scan_error(dir, {(dir / "scene0042_00_2d-label-filt.zip").string(), "not a readable zip"});
  fs::remove_all(dir.parent_path());

  // A damaged member: found when its frame is read (CRC or PNG check).
  dir = write_export("badzip2");
  write_label_folders(dir);
  zip_folder(dir, "label-filt", /*stored=*/true);
  const fs::path zip = dir / "scene0042_00_2d-label-filt.zip";
  std::vector<char> bytes = read_bytes(zip);
  // The second stored PNG is frame 10's (members are sorted): flip bytes
  // just past its header chunk, well inside the member.
  const std::string signature = "\x89PNG";
  const size_t first = std::search(bytes.begin(), bytes.end(), signature.begin(), signature.end()) - bytes.begin();
  const size_t second =
      std::search(bytes.begin() + first + 4, bytes.end(), signature.begin(), signature.end()) - bytes.begin();
  ASSERT_LT(second, bytes.size());
  for (size_t k = 40; k < 48; ++k) bytes[second + k] ^= 0x33;
  write_bytes(zip, bytes);
  const auto scan = host::open_scan(dir);
  EXPECT_NO_THROW(scan->read_frame(0));  // frame 0's member is intact
  try {
    scan->read_frame(2);
    FAIL() << "expected a ScanError";
  } catch (const host::ScanError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(zip.string()), std::string::npos) << what;
    EXPECT_NE(what.find("label-filt/10.png"), std::string::npos) << what;
    EXPECT_NE(what.find("CRC"), std::string::npos) << what;
  }
  fs::remove_all(dir.parent_path());
}

// A frame number past 2^32 - 1 in a file name is one error naming the file
// (issue 21: "semfuse: stoul" for 99999999999999999999; 4294967296 became
// frame 0), in each layout that numbers its files.
TEST(ScanErrors, FrameNumbersPastUint32NameTheFile) {
  const fs::path root = fresh_dir("numbers");
  const auto camera = simulation::PinholeCamera::with_fov(64, 48, 60.0);
  simulation::RgbdFrame frame;
  frame.width = 64;
  frame.height = 48;
  frame.depth_mm = depth_pattern(64, 48, 0);
  frame.rgb = busy_rgb(64, 48, 0);
  simulation::write_frame_folder(root / "frames", camera, {frame});
  for (const char* number : {"99999999999999999999", "4294967296"}) {
    const fs::path depth = root / "frames" / ("frame-" + std::string(number) + ".depth.png");
    fs::copy_file(root / "frames" / "frame-000000.depth.png", depth);
    expect_scan_error(root / "frames", {depth.string(), std::string("frame number ") + number,
                                        "out of range (at most 4294967295)"});
    fs::remove(depth);
  }
  EXPECT_NO_THROW(host::open_scan(root / "frames"));

  const fs::path dir = write_export("numbers-export");
  fs::copy_file(dir / "depth" / "2.png", dir / "depth" / "4294967296.png");
  expect_scan_error(dir, {(dir / "depth" / "4294967296.png").string(), "frame number 4294967296"});
  fs::remove(dir / "depth" / "4294967296.png");
  write_label_folders(dir);
  fs::copy_file(dir / "label-filt" / "0.png", dir / "label-filt" / "99999999999999999999.png");
  expect_scan_error(dir, {(dir / "label-filt" / "99999999999999999999.png").string(), "frame number"});
  zip_folder(dir, "label-filt");
  expect_scan_error(dir, {"scene0042_00_2d-label-filt.zip: label-filt/99999999999999999999.png", "frame number"});
  fs::remove_all(root);
  fs::remove_all(dir.parent_path());
}

// Images whose bytes are another format than their name or the .sens
// header says. OpenCV picks its decoder from the bytes, and decoded a BMP or
// TIFF as readily as a PNG (found by tests/fuzz/fuzz_frame_folder: a DICOM
// file named frame-000000.color.png made OpenCV's GDCM reader ask for 3.2
// GB); each is refused now, before any decoder sees it.
TEST(ImageErrors, AnotherFormatUnderAnImageName) {
  auto encoded = [](const std::string& ext, const cv::Mat& image) {
    std::vector<uint8_t> bytes;
    EXPECT_TRUE(cv::imencode(ext, image, bytes));
    return std::vector<char>(bytes.begin(), bytes.end());
  };
  const cv::Mat bgr(48, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  const cv::Mat depth(48, 64, CV_16UC1, cv::Scalar(1000));
  const fs::path root = fresh_dir("other-format");

  // A frame folder: a BMP as the colour PNG, then a TIFF as the depth PNG.
  simulation::RgbdFrame frame;
  frame.width = 64;
  frame.height = 48;
  frame.depth_mm = depth_pattern(64, 48, 0);
  frame.rgb = busy_rgb(64, 48, 0);
  simulation::write_frame_folder(root / "frames", simulation::PinholeCamera::with_fov(64, 48, 60.0), {frame});
  const fs::path color = root / "frames" / "frame-000000.color.png";
  const fs::path depth_png = root / "frames" / "frame-000000.depth.png";
  write_bytes(color, encoded(".bmp", bgr));
  expect_scan_error(root / "frames", {color.string(), "not a readable PNG image", "PNG signature"});
  write_png(color, bgr);
  write_bytes(depth_png, encoded(".tiff", depth));
  expect_scan_error(root / "frames", {depth_png.string(), "not a readable PNG image", "PNG signature"});

  // A .sens whose header says PNG colour, holding a BMP.
  SensBytes b;
  b.header(small_header(64, 48, 64, 48, SensColorCompression::png, SensDepthCompression::raw), 1);
  b.frame(Eigen::Matrix4f::Identity(), 0, 0, encoded(".bmp", bgr), as_bytes(depth_pattern(64, 48, 0)));
  b.put(uint64_t(0));
  write_bytes(root / "bmp.sens", b.bytes);
  expect_scan_error(root / "bmp.sens", {(root / "bmp.sens").string(), "frame 0", "colour PNG does not decode",
                                        "no PNG signature"});

  // A label image that is a TIFF, in a folder and in ScanNet's zip.
  const fs::path scene = write_export("other-format-labels");
  write_label_folders(scene);
  auto labels = label_pattern(128, 96, 0, 1000);
  write_bytes(scene / "label-filt" / "0.png", encoded(".tiff", mat16(labels, 128, 96)));
  expect_scan_error(scene, {(scene / "label-filt" / "0.png").string(), "not a readable PNG image"});
  zip_folder(scene, "label-filt");
  expect_scan_error(scene, {(scene / "scene0042_00_2d-label-filt.zip").string(), "label-filt/0.png",
                            "not a readable PNG image"});
  fs::remove_all(scene.parent_path());
  fs::remove_all(root);
}

// ------------------------------------------------------- end to end

class SensReconstruct : public GpuTest {
 protected:
  // Four frames of the analytic box room at 160x120.
  void SetUp() override {
    GpuTest::SetUp();
    dir_ = fresh_dir("e2e-" + std::string(testing::UnitTest::GetInstance()->current_test_info()->name()));
    const auto scene = simulation::AnalyticScene::box_room();
    const auto poses = simulation::handheld_trajectory(scene, 4, 5);
    for (int i = 0; i < 4; ++i) {
      frames_.push_back(simulation::render_rgbd(scene, camera_, poses[i], {}, simulation::frame_seed(5, i)));
      // .sens stores float32 poses; other layouts get the same numbers.
      frames_.back().camera_to_world = frames_.back().camera_to_world.cast<float>().cast<double>();
    }
  }
  void TearDown() override {
    fs::remove_all(dir_);
    GpuTest::TearDown();
  }
  // `lost`: a frame whose pose is written as -inf (tracking lost).
  void write(const fs::path& file, SensColorCompression cc, SensDepthCompression dc, int lost = -1) const {
    host::SensHeader h;
    h.sensor_name = "analytic";
    h.color_intrinsic = h.depth_intrinsic =
        pinhole4(float(camera_.fx), float(camera_.fy), float(camera_.cx), float(camera_.cy));
    h.color_compression = cc;
    h.depth_compression = dc;
    h.color_width = h.depth_width = 160;
    h.color_height = h.depth_height = 120;
    host::SensWriter w(file, h);
    for (size_t i = 0; i < frames_.size(); ++i) {
      Eigen::Matrix4d pose = frames_[i].camera_to_world;
      if (int(i) == lost) pose.setConstant(-std::numeric_limits<double>::infinity());
      w.add_frame(frames_[i].rgb, frames_[i].depth_mm, pose);
    }
    w.finish();
  }

  simulation::PinholeCamera camera_ = simulation::PinholeCamera::with_fov(160, 120, 60.0);
  std::vector<simulation::RgbdFrame> frames_;
  fs::path dir_;
};

// The same frames as a .sens (PNG colour, raw depth) and as a frame folder
// give the same mesh, vertex for vertex.
TEST_F(SensReconstruct, SensMatchesTheFrameFolder) {
  simulation::write_frame_folder(dir_ / "folder", camera_, frames_);
  write(dir_ / "exact.sens", SensColorCompression::png, SensDepthCompression::raw);
  std::atomic<bool> stop{false};
  host::Reconstruction from_folder(ctx(), {});
  const host::ReconstructResult a = from_folder.run(*host::open_scan(dir_ / "folder"), nullptr, stop);
  host::Reconstruction from_sens(ctx(), {});
  const host::ReconstructResult b = from_sens.run(*host::open_scan(dir_ / "exact.sens"), nullptr, stop);
  ASSERT_EQ(b.frames_integrated, 4u);
  ASSERT_GT(b.mesh.triangle_count(), 1000u);
  EXPECT_EQ(a.mesh.positions, b.mesh.positions);
  EXPECT_EQ(a.mesh.colors, b.mesh.colors);
  EXPECT_EQ(a.mesh.indices, b.mesh.indices);
}

// `semfuse reconstruct` on a ScanNet-style scene folder (JPEG, zlib, one
// lost pose): a mesh, and a report that counts the skipped frame.
TEST_F(SensReconstruct, ReconstructCommandReadsASceneFolder) {
  fs::create_directories(dir_ / "scene0007_00");
  write(dir_ / "scene0007_00" / "scene0007_00.sens", SensColorCompression::jpeg, SensDepthCompression::zlib, 2);
  std::vector<std::string> args = {"semfuse", "reconstruct", (dir_ / "scene0007_00").string(),
                                   "-o",      (dir_ / "out").string(), "--quiet"};
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  ASSERT_EQ(host::run_semfuse(static_cast<int>(argv.size()), argv.data()), 0);
  std::ifstream report_file(dir_ / "out" / "report.json");
  const nlohmann::json report = nlohmann::json::parse(report_file);
  EXPECT_EQ(report["layout"], "scannet scene");
  EXPECT_EQ(report["frames"]["total"], 4);
  EXPECT_EQ(report["frames"]["integrated"], 3);
  EXPECT_EQ(report["frames"]["skipped"], 1);
  EXPECT_GT(report["mesh"]["triangles"].get<int>(), 1000);
  const engine::TriangleMesh mesh = host::read_ply(dir_ / "out" / "mesh.ply");
  EXPECT_EQ(mesh.triangle_count(), report["mesh"]["triangles"].get<size_t>());
}

}  // namespace
}  // namespace semfuse::test
