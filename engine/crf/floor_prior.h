#pragma once
// The floor prior of seed 002 (section 5.2): a plane fitted by RANSAC to the
// vertices confident of being floor, and the floor confidence of every
// vertex farther from it than a threshold set to zero (a table top is not a
// floor, however floor-like its 2D predictions were). Deterministic: the
// hypotheses come from a seeded generator over a fixed sample.

#include <array>
#include <cstdint>
#include <vector>

#include "engine/crf/crf_params.h"

namespace semfuse::engine {

struct FloorPriorResult {
  bool plane_found = false;
  std::array<float, 4> plane{0, 0, 0, 0};  // n.x + d = 0, |n| = 1
  uint32_t samples = 0;        // confident floor vertices
  uint32_t inliers = 0;        // of the samples, within inlier_distance of the plane
  uint32_t suppressed = 0;     // vertices whose floor confidence was set to zero
};

// `confidences`: N x C normalised distributions, changed in place (the floor
// column zeroed and the row renormalised where the vertex lies far from the
// plane). `positions`: N x 3.
FloorPriorResult apply_floor_prior(const std::vector<float>& positions, std::vector<float>& confidences,
                                   uint32_t class_count, const FloorPriorParams& params);

}  // namespace semfuse::engine
