#include "host/scan/frame_folder_source.h"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>

#include "engine/util/stopwatch.h"
#include "host/scan/camera_checks.h"
#include "host/scan/camera_files.h"
#include "host/scan/frame_number.h"
#include "host/scan/image_signature.h"

namespace semfuse::host {
namespace fs = std::filesystem;

bool FrameFolderSource::detect(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("frame-", 0) == 0 && name.size() > 10 && name.find(".depth.png") != std::string::npos) return true;
  }
  return false;
}

FrameFolderSource::FrameFolderSource(const fs::path& dir) : dir_(dir) {
  static const std::regex depth_name(R"(frame-(\d+)\.depth\.png)");
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (!std::regex_match(name, m, depth_name)) continue;
    Entry entry;
    entry.number = frame_number_in_name(m[1].str(), e.path().string());
    const std::string stem = "frame-" + m[1].str();
    entry.depth = e.path();
    entry.pose = dir / (stem + ".pose.txt");
    for (const char* ext : {".color.png", ".color.jpg"}) {
      if (fs::exists(dir / (stem + ext))) entry.color = dir / (stem + ext);
    }
    entries_.push_back(entry);
  }
  if (entries_.empty()) throw ScanError(dir.string() + ": no frame-NNNNNN.depth.png files");
  std::sort(entries_.begin(), entries_.end(), [](const Entry& a, const Entry& b) { return a.number < b.number; });

  fs::path intrinsics;
  for (const char* name : {"intrinsics.K.txt", "camera-intrinsics.txt", "intrinsic_depth.txt"}) {
    if (fs::exists(dir / name)) {
      intrinsics = dir / name;
      break;
    }
  }
  if (intrinsics.empty()) throw ScanError(dir.string() + ": no intrinsics.K.txt (3x3 pinhole matrix)");
  info_.layout = "frame folder";
  info_.frame_count = entries_.size();
  info_.depth_intrinsics = pinhole_from(read_intrinsic_matrix(intrinsics), intrinsics.string());
  info_.depth_unit = 0.001f;
  // Poses are a few bytes each: read them all now, so the number of frames
  // with lost tracking is known before fusion starts.
  for (Entry& e : entries_) {
    if (!fs::exists(e.pose)) throw ScanError(e.pose.string() + ": missing pose file");
    e.camera_to_world = read_matrix4(e.pose);
    if (!is_usable_pose(e.camera_to_world)) ++info_.invalid_pose_count;
  }
  require_image_file(entries_.front().depth, ImageFormat::png);
  const cv::Mat first = cv::imread(entries_.front().depth.string(), cv::IMREAD_UNCHANGED);
  if (first.empty()) throw ScanError(entries_.front().depth.string() + ": not a readable PNG image");
  info_.depth_width = static_cast<uint32_t>(first.cols);
  info_.depth_height = static_cast<uint32_t>(first.rows);
  check_image_size(info_.depth_width, info_.depth_height, "depth", entries_.front().depth.string());
  check_intrinsics_fit(info_.depth_intrinsics, info_.depth_width, info_.depth_height, intrinsics.string());
  if (!entries_.front().color.empty()) {
    require_image_file(entries_.front().color, image_format_of(entries_.front().color));
    const cv::Mat color = cv::imread(entries_.front().color.string(), cv::IMREAD_COLOR);
    if (color.empty()) throw ScanError(entries_.front().color.string() + ": not a readable image");
    info_.color_width = static_cast<uint32_t>(color.cols);
    info_.color_height = static_cast<uint32_t>(color.rows);
  }
}

Frame FrameFolderSource::read_frame(size_t i) const {
  const engine::Stopwatch clock;
  if (i >= entries_.size()) throw std::out_of_range("frame position out of range");
  const Entry& e = entries_[i];
  Frame f;
  f.index = e.number;
  f.depth_unit = info_.depth_unit;
  f.intrinsics = info_.depth_intrinsics;

  require_image_file(e.depth, ImageFormat::png);
  const cv::Mat depth = cv::imread(e.depth.string(), cv::IMREAD_UNCHANGED);
  if (depth.empty()) throw ScanError(e.depth.string() + ": missing or not a readable PNG image");
  if (depth.type() != CV_16UC1) {
    throw ScanError(e.depth.string() + ": depth must be a 16-bit single-channel PNG");
  }
  if (static_cast<uint32_t>(depth.cols) != info_.depth_width ||
      static_cast<uint32_t>(depth.rows) != info_.depth_height) {
    throw ScanError(e.depth.string() + ": " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                    " differs from the scan's " + std::to_string(info_.depth_width) + "x" +
                    std::to_string(info_.depth_height));
  }
  f.width = info_.depth_width;
  f.height = info_.depth_height;
  f.depth.assign(depth.ptr<uint16_t>(), depth.ptr<uint16_t>() + size_t(f.width) * f.height);

  if (!e.color.empty()) {
    require_image_file(e.color, image_format_of(e.color));
    cv::Mat color = cv::imread(e.color.string(), cv::IMREAD_COLOR);
    if (color.empty()) throw ScanError(e.color.string() + ": not a readable image");
    // Colour at another resolution is assumed to share the depth camera's
    // field of view and is resampled onto the depth pixels.
    if (color.cols != depth.cols || color.rows != depth.rows) {
      cv::resize(color, color, depth.size(), 0, 0, cv::INTER_AREA);
    }
    f.rgba.resize(size_t(f.width) * f.height);
    cv::Mat rgba(color.rows, color.cols, CV_8UC4, f.rgba.data());
    cv::cvtColor(color, rgba, cv::COLOR_BGR2RGBA);
  }

  f.camera_to_world = e.camera_to_world;
  f.pose_valid = is_usable_pose(f.camera_to_world);
  f.decode_ms = clock.elapsed_ms();
  return f;
}

}  // namespace semfuse::host
