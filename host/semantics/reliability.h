#pragma once
// The per-pixel reliability of a 2D segmentation, W_F = W^D * W^B (seed 002,
// section 5.1):
// - W^D, depth-based accuracy: a 4th-degree polynomial in the pixel's depth,
//   fitted to how accurate the 2D network is at each depth (too close and too
//   far are less accurate); `semfuse fit-depth-weight` fits it from frames
//   with ground-truth labels;
// - W^B, boundary misalignment, for the layout classes (wall, floor) only:
//   where the depth range in the 7x7 window exceeds 0.30 m,
//   1 / (1 + exp(-alpha (r - beta))) with r = (d - d_min) / (d_max - d_min),
//   alpha 8, beta 0.5; 1 elsewhere.
// `naive` weights (1 everywhere) are for ablations.

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::host {

struct DepthAccuracyCurve {
  std::array<double, 5> coefficients{};  // c0 + c1 d + ... + c4 d^4, d in metres
  double depth_lo = 0.0, depth_hi = 10.0; // outside, the curve holds its end value

  double at(double depth_m) const;  // clamped to [0, 1]
  // Least squares over (depth, accuracy) samples with weights (pixel counts).
  static DepthAccuracyCurve fit(const std::vector<double>& depths, const std::vector<double>& accuracies,
                                const std::vector<double>& weights);
  // Shaped like the paper's Fig. 4: lowest close to the camera, highest at
  // 1.5-2.5 m, falling off slowly beyond.
  static DepthAccuracyCurve paper_like();
  // "c0,c1,c2,c3,c4" or "c0,c1,c2,c3,c4@lo:hi" (the range in metres, as a
  // fit gives it; without one, 0 .. 10); throws std::invalid_argument.
  static DepthAccuracyCurve parse(const std::string& text);
  // The form parse() reads, with the range where it is not 0 .. 10.
  std::string to_string() const;
};

struct BoundaryWeightParams {
  int window = 7;         // pixels, odd
  double jump = 0.30;     // metres of depth range that make a boundary
  double alpha = 8.0, beta = 0.5;
};

struct ReliabilityWeights {
  std::vector<float> depth_weight;     // W^D per pixel (0 where depth is missing)
  std::vector<float> boundary_weight;  // W^B per pixel
};

// For a depth image in sensor units (0 = missing).
ReliabilityWeights compute_reliability(const uint16_t* depth, uint32_t width, uint32_t height, float depth_unit,
                                       const DepthAccuracyCurve& curve, const BoundaryWeightParams& boundary,
                                       bool naive);

}  // namespace semfuse::host
