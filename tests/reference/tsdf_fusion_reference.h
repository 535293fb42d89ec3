#pragma once
// Plain CPU TSDF fusion, the twin of engine/fusion: the same block
// allocation (3-D DDA along each ray's truncation band), the same projective
// update, the same garbage collection, written as loops over std::map blocks.
// It computes with the engine's own frame constants (make_frame_params) and
// the same float operations in the same order, so on lavapipe the two agree
// bit for bit.

#include <cstddef>
#include <optional>
#include <set>

#include "engine/fusion/fusion_types.h"
#include "tests/reference/block_map.h"

namespace semfuse::reference {

// Where voxel (gx, gy, gz) (global voxel coordinates) lands in a frame: the
// nearest pixel, its measured depth and the voxel's camera z; nothing when
// it is behind the camera, outside the image, or the pixel's depth is out of
// range. The integration passes' projection, shared by the CPU twins.
struct VoxelInView {
  size_t pixel = 0;  // v * width + u
  float depth = 0;   // metres
  float camera_z = 0;
};
std::optional<VoxelInView> view_voxel(const engine::GpuFrameParams& p, const engine::FusionFrame& frame, int gx,
                                      int gy, int gz);

class TsdfFusionReference {
 public:
  explicit TsdfFusionReference(const engine::TsdfParams& params);

  void integrate(const engine::FusionFrame& frame);
  // Frees blocks with no observed voxel inside the band; returns how many.
  size_t collect_garbage();

  const BlockMap& volume() const { return volume_; }
  // Blocks the last frame's rays touched.
  const std::set<engine::BlockCoord, BlockCoordLess>& last_touched() const { return touched_; }

 private:
  void touch_ray_blocks(const engine::GpuFrameParams& p, const engine::FusionFrame& frame, uint32_t u,
                        uint32_t v);
  void integrate_block(const engine::GpuFrameParams& p, const engine::FusionFrame& frame,
                       const engine::BlockCoord& b, Block& block);

  engine::TsdfParams params_;
  BlockMap volume_;
  std::set<engine::BlockCoord, BlockCoordLess> touched_;
  uint32_t frames_ = 0;
};

}  // namespace semfuse::reference
