#pragma once
// Constants the GPU permutohedral lattice and its CPU twin share, so both
// approximate the same Gaussian with the same scale.
//
// Elevation (Adams et al. 2010): a feature f in kernel units (the Gaussian
// is exp(-|f_i - f_j|^2 / 2)) is scaled per coordinate by
// kLatticeSpread * (d + 1) * sqrt(2/3) / sqrt((i + 1)(i + 2)) and lifted onto
// the hyperplane of the (d+1)-dimensional lattice. The blur's [1/2 1 1/2]
// along each of the d + 1 directions then stands for that Gaussian; splat and
// slice widen it a little and scale it, which kLatticeSpread and the
// per-dimension gain undo (both measured against the exact filter on dense
// random points, tests/test_crf.cpp: LatticeMatchesExactGaussian).

#include <cmath>
#include <cstdint>

namespace semfuse::engine {

constexpr uint32_t kMinLatticeDims = 3;
constexpr uint32_t kMaxLatticeDims = 7;

// The spread widens the elevation so the lattice's effective kernel has the
// Gaussian's width, the gain scales its response to the Gaussian's; both
// measured for d = 3 .. 7 on points along 2-D surfaces and in 3-D volumes
// embedded in d dimensions, where the lattice's sum over neighbours matched
// the exact one on both (equal width) at this scale (equal mass).
float lattice_spread(uint32_t dims);
float lattice_gain(uint32_t dims);

inline float lattice_scale(uint32_t dims, uint32_t i) {
  const double inv_std = std::sqrt(2.0 / 3.0) * (dims + 1) * lattice_spread(dims);
  return float(inv_std / std::sqrt(double(i + 1) * (i + 2)));
}

}  // namespace semfuse::engine
