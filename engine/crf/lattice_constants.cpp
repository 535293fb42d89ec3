#include "engine/crf/lattice_constants.h"

#include <stdexcept>

namespace semfuse::engine {
namespace {

// Index dims - kMinLatticeDims. Measured with the CPU twin
// (reference::PermutohedralLatticeCpu), which the GPU lattice matches.
constexpr float kSpread[] = {1.098f, 1.120f, 1.092f, 1.091f, 1.039f};
constexpr float kGain[] = {1.599f, 2.029f, 2.404f, 2.951f, 3.184f};

uint32_t index_of(uint32_t dims) {
  if (dims < kMinLatticeDims || dims > kMaxLatticeDims) {
    throw std::invalid_argument("the permutohedral lattice takes 3 .. 7 feature dimensions");
  }
  return dims - kMinLatticeDims;
}

}  // namespace

float lattice_spread(uint32_t dims) { return kSpread[index_of(dims)]; }
float lattice_gain(uint32_t dims) { return kGain[index_of(dims)]; }

}  // namespace semfuse::engine
