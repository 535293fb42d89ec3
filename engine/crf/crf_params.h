#pragma once
// The fully connected CRF over mesh vertices (seed 002, eq. 5-11): its
// parameters, and the per-run model every mean-field implementation reads
// (the GPU one in engine/crf/dense_crf.h, the CPU twins in tests/reference):
// the unary of eq. 6 after the floor prior, the three kernels' features in
// kernel units (each coordinate divided by its theta, so every kernel is
// exp(-|f_i - f_j|^2 / 2)), and the factored semantic kernel: the argmax
// class group of each vertex and the C x C table
// T(a, b) = exp(-|M_a - M_b|^2 / 2 theta_s^2) of confusion rows.

#include <cstdint>
#include <string>
#include <vector>

namespace semfuse::engine {

struct FloorPriorParams {
  int32_t floor_class = -1;        // class index of "floor" in the run's order; -1: no prior
  float confident = 0.5f;          // a floor sample has normalised C_floor >= this and floor as its argmax
  float inlier_distance = 0.03f;   // RANSAC inlier band (m)
  float max_distance = 0.1f;       // vertices farther than this from the plane lose their floor confidence (m)
  uint32_t iterations = 256;       // RANSAC hypotheses
  uint32_t min_samples = 50;       // fewer confident floor vertices: no plane, no prior
  uint64_t seed = 1;               // the RANSAC draws are seeded: same mesh, same plane
};

struct CrfParams {
  uint32_t iterations = 5;
  float theta_p = 0.1f;   // position (m), all three kernels
  float theta_c = 0.1f;   // colour, RGB in 0..1
  float theta_n = 0.1f;   // normal
  float theta_s = 0.3f;   // confusion row
  float w_a = 10.0f;      // appearance
  float w_n = 10.0f;      // smoothness
  float w_s = 3.0f;       // semantic
  float lambda_r = 1.5f;  // eq. 6
  // Row-major C x C confusion matrix P(predicted | true), rows normalised;
  // empty: the identity (the semantic kernel then joins only vertices of the
  // same argmax class).
  std::vector<float> confusion;
  FloorPriorParams floor;

  // Throws std::invalid_argument naming the bad value.
  void validate(uint32_t class_count) const;
};

}  // namespace semfuse::engine
