#pragma once
// The folder layout ScanNet's SensReader exports a .sens file into:
//   color/N.jpg            colour (JPEG; PNG also read)
//   depth/N.png            16-bit depth in millimetres
//   pose/N.txt             4x4 camera-to-world
//   intrinsic/intrinsic_color.txt, intrinsic_depth.txt   4x4 (or 3x3) pinhole
//   intrinsic/extrinsic_color.txt, extrinsic_depth.txt   4x4 camera-to-rig, optional (identity)
// with frames numbered 0..N-1 (sorted numerically; gaps allowed), plus the
// optional 2D annotations label-filt/ and instance-filt/ as folders or as
// ScanNet's <scene>_2d-label-filt.zip / _2d-instance-filt.zip archives.
// Colour is registered to depth as for .sens (host/scan/color_registration.h),
// JPEG colour finer than depth decoded reduced as there.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "host/scan/color_registration.h"
#include "host/scan/label_images.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {

class ScanNetExportSource : public ScanSource {
 public:
  explicit ScanNetExportSource(const std::filesystem::path& dir);
  // Which of color/, depth/, pose/ and intrinsic/ `dir` holds; the layout
  // is this one when it holds all four.
  static std::vector<std::string> present_folders(const std::filesystem::path& dir);
  static bool detect(const std::filesystem::path& dir) { return present_folders(dir).size() == 4; }

  const ScanInfo& info() const override { return info_; }
  Frame read_frame(size_t i) const override;

 private:
  struct Entry {
    uint32_t number = 0;
    std::filesystem::path color, depth;
    Eigen::Matrix4d camera_to_world;  // read at open time: pose files are small
  };
  std::filesystem::path dir_;
  std::vector<Entry> entries_;
  ScanInfo info_;
  std::optional<ColorRegistration> registration_;
  // For JPEG colour, decoded reduced by jpeg_reduction_ (1: at full size).
  uint32_t jpeg_reduction_ = 1;
  std::optional<ColorRegistration> jpeg_registration_;
  FrameLabels labels_;
};

}  // namespace semfuse::host
