#include "tests/reference/semantic_fusion_reference.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace semfuse::reference {

SemanticFusionReference::SemanticFusionReference(const engine::TsdfParams& tsdf, const engine::SemanticParams& params)
    : tsdf_(tsdf), params_(params) {}

void SemanticFusionReference::integrate(const engine::FusionFrame& frame, const std::vector<uint32_t>& pixel_records,
                                        const TsdfFusionReference& geometry) {
  const engine::GpuFrameParams p = engine::make_frame_params(frame, tsdf_, 0, 0);
  const uint32_t classes = params_.class_count;
  const float band = params_.band_voxels > 0.0f ? std::min(params_.band_voxels * tsdf_.voxel_size, tsdf_.truncation())
                                                : tsdf_.truncation();
  const auto is_layout = [&](uint32_t c) {
    return static_cast<int32_t>(c) == params_.wall_class || static_cast<int32_t>(c) == params_.floor_class;
  };
  // Follow the geometry's block set: what it freed is gone here too.
  for (auto it = blocks_.begin(); it != blocks_.end();) {
    it = geometry.volume().blocks.count(it->first) ? std::next(it) : blocks_.erase(it);
  }
  for (const engine::BlockCoord& b : geometry.last_touched()) {
    if (!geometry.volume().blocks.count(b)) continue;  // freed by this frame's collection
    auto [it, inserted] = blocks_.try_emplace(b);
    if (inserted)
      it->second.assign(engine::kBlockVoxels, SemanticVoxel{std::vector<uint16_t>(classes, 0), 0, 0, 0});
    SemanticBlockState& block = it->second;
    for (int z = 0; z < kSignedBlockSide; ++z) {
      for (int y = 0; y < kSignedBlockSide; ++y) {
        for (int x = 0; x < kSignedBlockSide; ++x) {
          // The voxel's pixel, exactly as the TSDF reference projects it.
          const std::optional<VoxelInView> seen = view_voxel(
              p, frame, b.x * kSignedBlockSide + x, b.y * kSignedBlockSide + y, b.z * kSignedBlockSide + z);
          if (!seen) continue;
          if (std::abs(seen->depth - seen->camera_z) > band) continue;  // only the voxels at the pixel's surface
          const size_t pixel = seen->pixel;

          const engine::SemanticPixel in = engine::dequantize_semantic_pixel(pixel_records, classes, pixel);
          if (!in.informative) continue;
          SemanticVoxel& v = block[local_index(x, y, z)];
          for (uint32_t m = 0; m < classes; ++m) {
            const float w_old = is_layout(m) ? v.layout_weight : v.other_weight;
            const float w = is_layout(m) ? in.layout_weight : in.other_weight;
            const float denominator = w_old + w;
            if (!(denominator > 0.0f)) continue;
            const float old_c = static_cast<float>(v.confidences[m]) * (1.0f / 65535.0f);
            const float blended = (w_old * old_c + w * in.confidences[m]) / std::max(denominator, 1e-30f);
            v.confidences[m] = static_cast<uint16_t>(std::nearbyint(std::clamp(blended, 0.0f, 1.0f) * 65535.0f));
          }
          v.other_weight += in.other_weight;
          v.layout_weight += in.layout_weight;
          v.observations += 1.0f;
        }
      }
    }
  }
}

}  // namespace semfuse::reference
