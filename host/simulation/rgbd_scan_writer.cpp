#include "host/simulation/rgbd_scan_writer.h"

#include "host/runtime/atomic_file.h"

#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace semfuse::simulation {

namespace {

void write_bytes_atomically(const std::filesystem::path& path, const void* data, size_t size) {
  host::AtomicFile file(path);
  file.stream().write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  file.commit();
}

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v == 0.0 ? 0.0 : v);  // no "-0"
  return buf;
}

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  // Level 1: these are test frames; speed matters more than size.
  if (!cv::imencode(".png", image, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    throw std::runtime_error(path.string() + ": PNG encoding failed");
  write_bytes_atomically(path, bytes.data(), bytes.size());
}

}  // namespace

std::filesystem::path frame_path(const std::filesystem::path& dir, int index, const char* suffix) {
  char name[64];
  std::snprintf(name, sizeof name, "frame-%06d.%s", index, suffix);
  return dir / name;
}

void write_intrinsics(const std::filesystem::path& dir, const PinholeCamera& c) {
  host::write_file_atomically(dir / "intrinsics.K.txt", number(c.fx) + " 0 " + number(c.cx) + "\n0 " +
                                                            number(c.fy) + " " + number(c.cy) + "\n0 0 1\n");
}

void write_frame(const std::filesystem::path& dir, int index, const RgbdFrame& f) {
  const size_t n = static_cast<size_t>(f.width) * f.height;
  if (f.width <= 0 || f.height <= 0 || f.depth_mm.size() != n || f.rgb.size() != 3 * n)
    throw std::invalid_argument("write_frame: frame " + std::to_string(index) + " has inconsistent image sizes");
  // cv::Mat headers over the frame's memory; OpenCV writes BGR.
  const cv::Mat rgb(f.height, f.width, CV_8UC3, const_cast<uint8_t*>(f.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  write_png(frame_path(dir, index, "color.png"), bgr);
  write_png(frame_path(dir, index, "depth.png"),
            cv::Mat(f.height, f.width, CV_16UC1, const_cast<uint16_t*>(f.depth_mm.data())));
  std::string pose;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) pose += number(f.camera_to_world(r, c)) + (c == 3 ? "\n" : " ");
  host::write_file_atomically(frame_path(dir, index, "pose.txt"), pose);
}

void write_frame_folder(const std::filesystem::path& dir, const PinholeCamera& camera,
                        const std::vector<RgbdFrame>& frames) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot create directory: " + ec.message());
  write_intrinsics(dir, camera);
  for (size_t i = 0; i < frames.size(); ++i) write_frame(dir, static_cast<int>(i), frames[i]);
}

}  // namespace semfuse::simulation
