#pragma once
// `semfuse synth`: a synthetic ScanNet-style scan with exact ground truth.
// A procedural room (room_generator.h) is rendered with the engine's
// rasterizer along a handheld path (camera_path.h); the sensor models
// (sensor_model.h) turn the clean renderings into noisy depth and shaded
// colour. Like ScanNet's, the ground-truth mesh holds the surface the scan
// observed (observed_surface.h): the room's triangles that some frame saw
// with a depth measurement the fusion keeps. The scan is written in
// ScanNet's own layout:
//
//   <out>/<name>/<name>.sens                               RGB-D frames and poses
//   <out>/<name>/<name>_vh_clean_2.ply                     ground-truth mesh: what the frames saw
//   <out>/<name>/<name>_vh_clean_2.labels.ply              ... with nyu40 labels
//   <out>/<name>/<name>_vh_clean_2.0.010000.segs.json      segments
//   <out>/<name>/<name>.aggregation.json                   objects
//   <out>/<name>/<name>_complete.ply, _complete.labels.ply the whole room
//   <out>/<name>/<name>_synth.json                         how it was made, the share observed
//   <out>/<name>/scannetv2-labels.combined.tsv             label map
//   <out>/<name>/label-filt/<i>.png, instance-filt/<i>.png 2D ground truth
//
// As in ScanNet, colour may come from a camera of its own (1296x968 beside
// 640x480 depth, each with ScanNet's intrinsics scaled to its size, one
// field of view): the room is then rendered once per camera, and the
// label-filt and instance-filt images are the colour camera's.
//
// <out> is an output folder (host/runtime/output_folder.h) whose one entry
// is the folder <name>: written whole in <out>'s staging folder and renamed
// into place when complete (an existing one, with `overwrite`, moved aside
// first). Same options and seed give the same bytes on the same device.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "host/scan/pixel_budget.h"  // ImageSize

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host {
class OutputFolder;
}

namespace semfuse::host::synth {

// ScanNet's colour camera (1296x968) beside its 640x480 depth.
inline constexpr ImageSize kScanNetDepthSize{640, 480}, kScanNetColorSize{1296, 968};

struct SynthOptions {
  std::filesystem::path out_dir;  // the scene folder is out_dir / name
  std::string name = "scene0000_00";
  int frames = 1500;  // ScanNet's scans have 1,000-3,000
  // Write every frame_step-th frame of a path frames * frame_step long (as
  // ScanNet's 25k-frame set keeps every 100th): a short scan over a whole
  // capture's walk.
  int frame_step = 1;
  // The depth camera: ScanNet's depth intrinsics scaled to this size.
  uint32_t width = kScanNetDepthSize.width, height = kScanNetDepthSize.height;
  // The colour camera, with ScanNet's colour intrinsics scaled to this size;
  // label-filt and instance-filt are at its size. Unset: the depth camera
  // takes the colour too (one size, one intrinsics). `semfuse synth` sets
  // kScanNetColorSize unless told --size.
  std::optional<ImageSize> color_size;
  uint64_t seed = 1;
  bool sensor_noise = true;  // false: exact depth (rounded to mm) and noise-free colour
  int jpeg_quality = 90;
  float max_edge = 0.04f;    // ground-truth mesh resolution, metres
  bool overwrite = false;    // replace an existing scene folder
  // Called after each frame with (done, total).
  std::function<void(size_t, size_t)> progress;
  // Checked between frames; returning true abandons the scan (nothing is left behind).
  std::function<bool()> interrupted;
};

struct SynthSummary {
  std::filesystem::path scene_dir;
  size_t frames = 0;
  size_t objects = 0;                  // in the room
  size_t objects_observed = 0;         // with a vertex in the ground truth
  size_t vertices = 0, triangles = 0;  // the ground-truth (observed) mesh
  size_t complete_vertices = 0, complete_triangles = 0;
  double complete_area_m2 = 0.0, observed_area_m2 = 0.0;

  double observed_area_share() const { return complete_area_m2 > 0.0 ? observed_area_m2 / complete_area_m2 : 0.0; }
};

// Checks the options and opens `options.out_dir` for the scan (created,
// locked, writable), refusing an existing scene folder without `overwrite`:
// what can fail before any work. Throws std::invalid_argument for bad
// options, std::runtime_error for the folder.
std::unique_ptr<OutputFolder> open_synthetic_scan_folder(const SynthOptions& options);

// Renders and writes the scan into `folder` (from open_synthetic_scan_folder
// for the same options) and publishes it. Throws std::runtime_error.
SynthSummary write_synthetic_scan(engine::vk::Context& context, const SynthOptions& options, OutputFolder& folder);
// Both in one call.
SynthSummary write_synthetic_scan(engine::vk::Context& context, const SynthOptions& options);

}  // namespace semfuse::host::synth
