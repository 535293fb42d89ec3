#pragma once
// Plain CPU semantic fusion (seed 002, eq. 1-4), the twin of
// engine/fusion/semantic_fusion: for every voxel of every block the frame
// touched that sees valid depth within the semantic band, per class m
//   C_m <- (W_m C_m + w_m c_m) / (W_m + w_m),   W_m <- W_m + w_m,
// where w_m = W^D for ordinary classes and W^D * W^B for the layout classes,
// so W_m takes only two values per voxel. It reads the same quantised pixel
// records as the GPU (engine::quantize_semantic_pixels) and keeps the
// confidences in the same 16-bit fixed point, so the two agree to rounding.
// It runs after a TsdfFusionReference on the same frame and follows its
// block set (new blocks start at zero, freed blocks are dropped).

#include <map>
#include <vector>

#include "engine/fusion/fusion_types.h"
#include "engine/fusion/semantic_fusion.h"
#include "tests/reference/tsdf_fusion_reference.h"

namespace semfuse::reference {

struct SemanticVoxel {
  std::vector<uint16_t> confidences;  // 16-bit fixed point, one per class
  float other_weight = 0, layout_weight = 0, observations = 0;
};
using SemanticBlockState = std::vector<SemanticVoxel>;  // engine::kBlockVoxels, local order

class SemanticFusionReference {
 public:
  SemanticFusionReference(const engine::TsdfParams& tsdf, const engine::SemanticParams& params);

  // `geometry` has just integrated `frame`.
  void integrate(const engine::FusionFrame& frame, const std::vector<uint32_t>& pixel_records,
                 const TsdfFusionReference& geometry);

  const std::map<engine::BlockCoord, SemanticBlockState, BlockCoordLess>& blocks() const { return blocks_; }

 private:
  engine::TsdfParams tsdf_;
  engine::SemanticParams params_;
  std::map<engine::BlockCoord, SemanticBlockState, BlockCoordLess> blocks_;
};

}  // namespace semfuse::reference
