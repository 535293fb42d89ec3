#include "host/scan/sens_source.h"

#include "engine/util/stopwatch.h"
#include "host/scan/camera_checks.h"
#include "host/scan/camera_files.h"

namespace semfuse::host {

SensSource::SensSource(const std::filesystem::path& file, std::string layout, const std::filesystem::path& labels_dir,
                       const std::string& scene)
    : reader_(file) {
  const SensHeader& h = reader_.header();
  const std::string name = file.string();
  RigCamera depth, color;
  depth.width = h.depth_width;
  depth.height = h.depth_height;
  depth.intrinsics = pinhole_from(h.depth_intrinsic.topLeftCorner<3, 3>().cast<double>(), name + ": depth intrinsic");
  check_intrinsics_fit(depth.intrinsics, depth.width, depth.height, name + ": depth intrinsic");
  depth.camera_to_rig = h.depth_extrinsic.cast<double>();
  check_rigid_transform(depth.camera_to_rig, name + ": depth extrinsic");
  color.width = h.color_width;
  color.height = h.color_height;
  color.intrinsics = pinhole_from(h.color_intrinsic.topLeftCorner<3, 3>().cast<double>(), name + ": colour intrinsic");
  check_intrinsics_fit(color.intrinsics, color.width, color.height, name + ": colour intrinsic");
  color.camera_to_rig = h.color_extrinsic.cast<double>();
  check_rigid_transform(color.camera_to_rig, name + ": colour extrinsic");
  if (h.color_compression == SensColorCompression::jpeg) color_reduction_ = color_reduction_for(color, depth);
  registration_.emplace(depth, reduced_camera(color, color_reduction_));

  info_.layout = std::move(layout);
  info_.frame_count = reader_.frame_count();
  info_.depth_width = h.depth_width;
  info_.depth_height = h.depth_height;
  info_.depth_intrinsics = depth.intrinsics;
  info_.depth_shift = h.depth_shift;
  info_.depth_unit = 1.0f / h.depth_shift;
  info_.color_width = h.color_width;
  info_.color_height = h.color_height;
  info_.color_intrinsics = color.intrinsics;
  info_.color_compression = sens_compression_name(h.color_compression);
  info_.depth_compression = sens_compression_name(h.depth_compression);
  info_.sensor_name = h.sensor_name;
  for (size_t i = 0; i < reader_.frame_count(); ++i) {
    if (!is_usable_pose(reader_.frame(i).camera_to_world.cast<double>())) ++info_.invalid_pose_count;
  }
  if (!labels_dir.empty()) labels_ = FrameLabels(labels_dir, scene);
  labels_.describe(info_);
  labels_.limit_pixels(PixelBudget::for_annotations(info_));
}

Frame SensSource::read_frame(size_t i) const {
  const engine::Stopwatch clock;
  SensImages images = reader_.read_frame(i, color_reduction_);
  Frame f;
  f.index = static_cast<uint32_t>(i);
  f.width = info_.depth_width;
  f.height = info_.depth_height;
  f.depth_unit = info_.depth_unit;
  f.intrinsics = info_.depth_intrinsics;
  const engine::Stopwatch registration_clock;
  f.rgba = registration_->apply(images.rgb.data(), images.depth.data(), f.depth_unit);
  f.registration_ms = registration_clock.elapsed_ms();
  f.depth = std::move(images.depth);
  f.camera_to_world = reader_.frame(i).camera_to_world.cast<double>();
  f.pose_valid = is_usable_pose(f.camera_to_world);
  labels_.read_into(f.index, f, reads_labels(), reads_instances());
  f.decode_ms = clock.elapsed_ms() - f.registration_ms;
  return f;
}

}  // namespace semfuse::host
