#include "host/scan/scannet_export_source.h"

#include <map>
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
namespace {

// Numbered files N.<ext> in `dir`, by number.
std::map<uint32_t, fs::path> numbered_files(const fs::path& dir, const std::regex& name) {
  std::map<uint32_t, fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string file = e.path().filename().string();
    if (std::regex_match(file, m, name)) out[frame_number_in_name(m[1].str(), e.path().string())] = e.path();
  }
  return out;
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

std::vector<std::string> ScanNetExportSource::present_folders(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const char* sub : {"color", "depth", "pose", "intrinsic"}) {
    if (fs::is_directory(dir / sub, ec)) out.push_back(sub);
  }
  return out;
}

ScanNetExportSource::ScanNetExportSource(const fs::path& dir) : dir_(dir) {
  const auto colors = numbered_files(dir / "color", std::regex(R"((\d+)\.(jpg|jpeg|png))"));
  const auto depths = numbered_files(dir / "depth", std::regex(R"((\d+)\.png)"));
  if (depths.empty() && colors.empty()) throw ScanError((dir / "depth").string() + ": no N.png depth images");

  // Every frame number that has any of its files must have all three.
  std::map<uint32_t, bool> numbers;
  for (const auto& [n, p] : colors) numbers[n] = true;
  for (const auto& [n, p] : depths) numbers[n] = true;
  for (const auto& [n, unused] : numbers) {
    Entry e;
    e.number = n;
    const std::string stem = std::to_string(n);
    const auto c = colors.find(n);
    const auto d = depths.find(n);
    if (d == depths.end()) {
      throw ScanError((dir / "depth" / (stem + ".png")).string() + ": missing depth image (frame " + stem +
                      " has a colour image)");
    }
    if (c == colors.end()) {
      throw ScanError((dir / "color" / (stem + ".jpg")).string() + ": missing colour image (frame " + stem +
                      " has a depth image)");
    }
    e.depth = d->second;
    e.color = c->second;
    const fs::path pose = dir / "pose" / (stem + ".txt");
    std::error_code ec;
    if (!fs::exists(pose, ec)) throw ScanError(pose.string() + ": missing pose file (frame " + stem + ")");
    e.camera_to_world = read_matrix4(pose);
    if (!is_usable_pose(e.camera_to_world)) ++info_.invalid_pose_count;
    entries_.push_back(std::move(e));
  }

  const fs::path intrinsic = dir / "intrinsic";
  RigCamera depth, color;
  for (auto [camera, name] : {std::pair{&depth, "intrinsic_depth.txt"}, std::pair{&color, "intrinsic_color.txt"}}) {
    camera->intrinsics = pinhole_from(read_intrinsic_matrix(intrinsic / name), (intrinsic / name).string());
  }
  for (auto [camera, name] : {std::pair{&depth, "extrinsic_depth.txt"}, std::pair{&color, "extrinsic_color.txt"}}) {
    std::error_code ec;
    if (!fs::exists(intrinsic / name, ec)) continue;
    camera->camera_to_rig = read_matrix4(intrinsic / name);
    check_rigid_transform(camera->camera_to_rig, (intrinsic / name).string());
  }

  // The sizes come from the first frame; every other frame must match.
  require_image_file(entries_.front().depth, ImageFormat::png);
  const cv::Mat first_depth = cv::imread(entries_.front().depth.string(), cv::IMREAD_UNCHANGED);
  if (first_depth.empty()) throw ScanError(entries_.front().depth.string() + ": not a readable PNG image");
  require_image_file(entries_.front().color, image_format_of(entries_.front().color));
  const cv::Mat first_color = cv::imread(entries_.front().color.string(), cv::IMREAD_COLOR);
  if (first_color.empty()) throw ScanError(entries_.front().color.string() + ": not a readable image");
  depth.width = static_cast<uint32_t>(first_depth.cols);
  depth.height = static_cast<uint32_t>(first_depth.rows);
  color.width = static_cast<uint32_t>(first_color.cols);
  color.height = static_cast<uint32_t>(first_color.rows);
  check_image_size(depth.width, depth.height, "depth", entries_.front().depth.string());
  check_image_size(color.width, color.height, "colour", entries_.front().color.string());
  check_intrinsics_fit(depth.intrinsics, depth.width, depth.height, (intrinsic / "intrinsic_depth.txt").string());
  check_intrinsics_fit(color.intrinsics, color.width, color.height, (intrinsic / "intrinsic_color.txt").string());
  registration_.emplace(depth, color);
  jpeg_reduction_ = color_reduction_for(color, depth);
  jpeg_registration_.emplace(depth, reduced_camera(color, jpeg_reduction_));

  info_.layout = "scannet export";
  info_.frame_count = entries_.size();
  info_.depth_width = depth.width;
  info_.depth_height = depth.height;
  info_.depth_intrinsics = depth.intrinsics;
  // Exported depth PNGs hold millimetres (ScanNet's depth shift of 1000).
  info_.depth_shift = 1000.0f;
  info_.depth_unit = 0.001f;
  info_.color_width = color.width;
  info_.color_height = color.height;
  info_.color_intrinsics = color.intrinsics;
  fs::path named = fs::absolute(dir).lexically_normal();
  if (named.filename().empty()) named = named.parent_path();
  labels_ = FrameLabels(dir, named.filename().string());
  labels_.describe(info_);
  labels_.limit_pixels(PixelBudget::for_annotations(info_));
}

Frame ScanNetExportSource::read_frame(size_t i) const {
  const engine::Stopwatch clock;
  if (i >= entries_.size()) throw std::out_of_range("frame position out of range");
  const Entry& e = entries_[i];
  Frame f;
  f.index = e.number;
  f.width = info_.depth_width;
  f.height = info_.depth_height;
  f.depth_unit = info_.depth_unit;
  f.intrinsics = info_.depth_intrinsics;

  require_image_file(e.depth, ImageFormat::png);
  const cv::Mat depth = cv::imread(e.depth.string(), cv::IMREAD_UNCHANGED);
  if (depth.empty()) throw ScanError(e.depth.string() + ": missing or not a readable PNG image");
  if (depth.type() != CV_16UC1) throw ScanError(e.depth.string() + ": depth must be a 16-bit single-channel PNG");
  if (uint32_t(depth.cols) != f.width || uint32_t(depth.rows) != f.height) {
    throw ScanError(e.depth.string() + ": " + size_text(depth.cols, depth.rows) + " differs from the scan's " +
                    size_text(int(f.width), int(f.height)));
  }
  f.depth.assign(depth.ptr<uint16_t>(), depth.ptr<uint16_t>() + size_t(f.width) * f.height);

  const ImageFormat color_format = image_format_of(e.color);
  require_image_file(e.color, color_format);
  // JPEG colour finer than depth through libjpeg's DCT scaling (the
  // reduced size rounds up, as reduced_camera's).
  const bool reduced = color_format == ImageFormat::jpeg && jpeg_reduction_ > 1;
  const int flags = !reduced ? cv::IMREAD_COLOR
                    : jpeg_reduction_ == 2 ? cv::IMREAD_REDUCED_COLOR_2
                    : jpeg_reduction_ == 4 ? cv::IMREAD_REDUCED_COLOR_4
                                           : cv::IMREAD_REDUCED_COLOR_8;
  const cv::Mat bgr = cv::imread(e.color.string(), flags);
  if (bgr.empty()) throw ScanError(e.color.string() + ": missing or not a readable image");
  const uint32_t r = reduced ? jpeg_reduction_ : 1;
  if (uint32_t(bgr.cols) != (info_.color_width + r - 1) / r || uint32_t(bgr.rows) != (info_.color_height + r - 1) / r) {
    throw ScanError(e.color.string() + ": " + size_text(bgr.cols, bgr.rows) + (reduced ? " reduced" : "") +
                    " differs from the scan's " + size_text(int(info_.color_width), int(info_.color_height)));
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const engine::Stopwatch registration_clock;
  f.rgba = (reduced ? jpeg_registration_ : registration_)->apply(rgb.ptr<uint8_t>(), f.depth.data(), f.depth_unit);
  f.registration_ms = registration_clock.elapsed_ms();

  f.camera_to_world = e.camera_to_world;
  f.pose_valid = is_usable_pose(f.camera_to_world);
  labels_.read_into(f.index, f, reads_labels(), reads_instances());
  f.decode_ms = clock.elapsed_ms() - f.registration_ms;
  return f;
}

}  // namespace semfuse::host
