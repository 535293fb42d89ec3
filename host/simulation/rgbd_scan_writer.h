#pragma once
// The scan-folder writer for rendered frames (rgbd_renderer.h), whose output
// semfuse reads: semfuse_simulation_scan_writer, which links OpenCV for the PNGs.

#include <filesystem>
#include <vector>

#include "host/simulation/rgbd_renderer.h"

namespace semfuse::simulation {

// The scan folder, file by file (each written to "<name>.partial" and
// renamed): intrinsics.K.txt (3x3), and per frame frame-NNNNNN.color.png
// (8-bit RGB), frame-NNNNNN.depth.png (16-bit mm), frame-NNNNNN.pose.txt
// (4x4 camera-to-world, full precision). Throws std::runtime_error with the
// path on failure.
void write_intrinsics(const std::filesystem::path& dir, const PinholeCamera& camera);
void write_frame(const std::filesystem::path& dir, int index, const RgbdFrame& frame);
void write_frame_folder(const std::filesystem::path& dir, const PinholeCamera& camera,
                        const std::vector<RgbdFrame>& frames);
std::filesystem::path frame_path(const std::filesystem::path& dir, int index, const char* suffix);  // "color.png"

}  // namespace semfuse::simulation
