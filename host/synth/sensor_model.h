#pragma once
// What a consumer RGB-D sensor makes of a perfect rendering. Depth: axial
// noise growing with the square of the distance (Nguyen et al. 2012, Kinect),
// disparity quantisation, holes at grazing angles and at depth edges, a
// working range and random dropouts. Colour: per-object albedo times a
// procedural texture, lit by a ceiling light, plus sensor noise.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "engine/camera/pinhole.h"
#include "host/synth/random.h"
#include "host/synth/room_generator.h"

namespace semfuse::host::synth {

struct DepthSensorModel {
  bool enabled = true;             // false: exact depth, rounded to millimetres, in range
  float min_range = 0.3f, max_range = 6.0f;  // metres
  float baseline_focal = 43.3f;    // metres x pixels (7.5 cm x 577 px) for quantisation
  float disparity_step = 0.125f;   // pixels
  float grazing_start = 75.0f;     // degrees from the surface normal where holes start ...
  float grazing_end = 86.0f;       // ... and where every pixel is a hole
  float edge_drop = 0.5f;          // probability of losing a pixel on a depth edge
  float dropout = 0.003f;          // probability of losing any other pixel
};

// A rendered view's inputs to the sensor models: camera z in metres (0 = no
// surface) and, for colour, the interpolated albedo and instance per pixel.
struct CleanView {
  uint32_t width = 0, height = 0;
  const float* depth = nullptr;
  const uint8_t* albedo = nullptr;       // RGBA8, 4 bytes per pixel
  const uint16_t* instances = nullptr;   // object id + 1, 0 = none
  engine::PinholeIntrinsics intrinsics;
  Eigen::Matrix4d camera_to_world = Eigen::Matrix4d::Identity();
};

// Depth in millimetres (0 = no measurement).
std::vector<uint16_t> simulate_depth(const CleanView& view, const DepthSensorModel& model, Random& rng);

// RGB8, row-major.
std::vector<uint8_t> simulate_color(const CleanView& view, const SynthRoom& room, bool noise, Random& rng);

}  // namespace semfuse::host::synth
