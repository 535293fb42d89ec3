#pragma once
// The "frame-NNNNNN" layout that ScanNet's SensReader and the 7-Scenes /
// tsdf-fusion samples use: frame-NNNNNN.depth.png (uint16 millimetres),
// frame-NNNNNN.color.{png,jpg}, frame-NNNNNN.pose.txt (4x4 camera-to-world)
// and one 3x3 intrinsics file (intrinsics.K.txt or camera-intrinsics.txt).
// Poses are read at open (they are small); images when a frame is read.

#include <filesystem>
#include <vector>

#include "host/scan/scan_source.h"

namespace semfuse::host {

class FrameFolderSource : public ScanSource {
 public:
  explicit FrameFolderSource(const std::filesystem::path& dir);
  // Whether `dir` looks like this layout.
  static bool detect(const std::filesystem::path& dir);

  const ScanInfo& info() const override { return info_; }
  Frame read_frame(size_t i) const override;

 private:
  struct Entry {
    uint32_t number;
    std::filesystem::path depth, color, pose;
    Eigen::Matrix4d camera_to_world;  // read at open
  };
  std::filesystem::path dir_;
  std::vector<Entry> entries_;
  ScanInfo info_;
};

}  // namespace semfuse::host
