#include "engine/fusion/fusion_types.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "engine/map/map_types.h"

namespace semfuse::engine {
namespace {

std::string number(float x) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", x);
  return text;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

}  // namespace

void TsdfParams::validate() const {
  require(voxel_size >= 0.005f && voxel_size <= 0.1f,
          "voxel size " + std::to_string(voxel_size) + " m is outside 0.005 .. 0.1 m");
  require(truncation_voxels >= 1.0f && truncation_voxels <= 16.0f,
          "truncation of " + std::to_string(truncation_voxels) + " voxels is outside 1 .. 16");
  require(depth_min > 0.0f && depth_max > depth_min,
          "depth range " + std::to_string(depth_min) + " .. " + std::to_string(depth_max) + " m is empty");
  require(max_weight >= 1.0f && max_weight <= static_cast<float>(kMaxVoxelWeight) && max_weight == std::floor(max_weight),
          "the weight cap " + number(max_weight) + " must be a whole number in 1 .. " +
              std::to_string(kMaxVoxelWeight) + " (a voxel keeps its weight in 16 bits)");
}

GpuFrameParams make_frame_params(const FusionFrame& frame, const TsdfParams& params, uint32_t pass_id,
                                 uint32_t table_capacity, uint32_t gc_epoch) {
  GpuFrameParams p{};
  const Eigen::Matrix4d& c2w = frame.camera_to_world;
  const Eigen::Matrix4d w2c = rigid_inverse(c2w);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      p.world_to_camera[r * 4 + c] = static_cast<float>(w2c(r, c));
      p.camera_to_world[r * 4 + c] = static_cast<float>(c2w(r, c));
    }
  }
  p.fx = frame.intrinsics.fx;
  p.fy = frame.intrinsics.fy;
  p.cx = frame.intrinsics.cx;
  p.cy = frame.intrinsics.cy;
  p.width = frame.width;
  p.height = frame.height;
  p.depth_pitch = depth_pitch_for(frame.width);
  p.depth_unit = frame.depth_unit;
  p.depth_min = params.depth_min;
  p.depth_max = params.depth_max;
  p.voxel_size = params.voxel_size;
  p.truncation = params.truncation();
  p.inv_block_size = 1.0f / (static_cast<float>(kBlockSide) * params.voxel_size);
  p.max_weight = params.max_weight;
  p.pass_id = pass_id;
  p.table_capacity = table_capacity;
  p.inv_fx = 1.0f / p.fx;
  p.inv_fy = 1.0f / p.fy;
  p.inv_truncation = 1.0f / p.truncation;
  p.gc_epoch = gc_epoch;
  return p;
}

std::vector<uint32_t> pack_rgba(const uint8_t* rgb, size_t pixels) {
  std::vector<uint32_t> out(pixels);
  for (size_t i = 0; i < pixels; ++i, rgb += 3) {
    out[i] = uint32_t(rgb[0]) | (uint32_t(rgb[1]) << 8) | (uint32_t(rgb[2]) << 16) | 0xFF000000u;
  }
  return out;
}

}  // namespace semfuse::engine
