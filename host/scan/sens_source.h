#pragma once
// A ScanNet .sens file as a scan: depth at its own resolution with the depth
// camera's intrinsics, colour registered to it (host/scan/color_registration.h),
// depth_unit = 1 / depth shift, and the 2D annotation images ScanNet keeps
// beside the file, when there are any (host/scan/label_images.h).

#include <filesystem>
#include <optional>
#include <string>

#include "host/scan/color_registration.h"
#include "host/scan/label_images.h"
#include "host/scan/scan_source.h"
#include "host/scan/sens_file.h"

namespace semfuse::host {

class SensSource : public ScanSource {
 public:
  // `layout` names how the scan was given ("sens file", "scannet scene");
  // annotation images are looked for in `labels_dir` under the
  // name `scene` (an empty `labels_dir`: none).
  SensSource(const std::filesystem::path& file, std::string layout, const std::filesystem::path& labels_dir,
             const std::string& scene);

  const ScanInfo& info() const override { return info_; }
  Frame read_frame(size_t i) const override;
  const SensReader& reader() const { return reader_; }

 private:
  SensReader reader_;
  ScanInfo info_;
  // JPEG colour is decoded reduced by this (1: at full size), and the
  // registration samples the reduced image.
  uint32_t color_reduction_ = 1;
  std::optional<ColorRegistration> registration_;
  FrameLabels labels_;
};

}  // namespace semfuse::host
