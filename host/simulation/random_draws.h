#pragma once
// Numbers drawn from a raw std::mt19937_64 stream by formula, not through
// the standard library's distributions (whose algorithms are the library's
// own), so that a seed gives the same frames and trajectories with any
// standard library.

#include <cstdint>
#include <random>

namespace semfuse::simulation {

// Uniform in [0, 1): the stream's top 53 bits.
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace semfuse::simulation
