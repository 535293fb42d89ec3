#pragma once
// `semfuse synth`: a synthetic ScanNet-style scan with exact ground truth.
// A procedural room (room_generator.h) is rendered with the engine's
// rasterizer along a handheld path (camera_path.h); the sensor models
// (sensor_model.h) turn the clean renderings into noisy depth and shaded
// colour. The scan is written in ScanNet's own layout:
//
//   <out>/<name>/<name>.sens                               RGB-D frames and poses
//   <out>/<name>/<name>_vh_clean_2.ply                     ground-truth mesh
//   <out>/<name>/<name>_vh_clean_2.labels.ply              ... with nyu40 labels
//   <out>/<name>/<name>_vh_clean_2.0.010000.segs.json      segments
//   <out>/<name>/<name>.aggregation.json                   objects
//   <out>/<name>/scannetv2-labels.combined.tsv             label map
//   <out>/<name>/label-filt/<i>.png, instance-filt/<i>.png 2D ground truth
//
// Everything is written under <name>.partial and renamed when complete.
// Same options and seed give the same bytes on the same device.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host::synth {

struct SynthOptions {
  std::filesystem::path out_dir;  // the scene folder is out_dir / name
  std::string name = "scene0000_00";
  int frames = 300;
  uint32_t width = 640, height = 480;
  uint64_t seed = 1;
  bool sensor_noise = true;  // false: exact depth (rounded to mm) and noise-free colour
  int jpeg_quality = 90;
  float max_edge = 0.05f;    // ground-truth mesh resolution, metres
  bool overwrite = false;    // replace an existing scene folder
  // Called after each frame with (done, total).
  std::function<void(size_t, size_t)> progress;
  // Checked between frames; returning true abandons the scan (nothing is left behind).
  std::function<bool()> interrupted;
};

struct SynthSummary {
  std::filesystem::path scene_dir;
  size_t frames = 0;
  size_t objects = 0;
  size_t vertices = 0, triangles = 0;
};

// Throws std::runtime_error (std::invalid_argument for bad options).
SynthSummary write_synthetic_scan(engine::vk::Context& context, const SynthOptions& options);

}  // namespace semfuse::host::synth
