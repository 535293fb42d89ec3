#pragma once
// What the fusion stage takes in: an RGB-D frame with its pinhole intrinsics
// and camera-to-world pose (engine/camera/pinhole.h), and the TSDF
// parameters. Also the exact constants block that the GPU passes read
// (shaders/common/frame.glsl), built here once so the CPU reference
// integrates from the very same floats.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/camera/pinhole.h"

namespace semfuse::engine {

struct FusionFrame {
  uint32_t width = 0, height = 0;
  const uint16_t* depth = nullptr;  // width*height sensor units, 0 = no measurement
  float depth_unit = 0.001f;        // metres per unit (1 / ScanNet's depth shift)
  const uint32_t* rgba = nullptr;   // optional width*height RGBA8 (R in the low byte), registered to depth
  PinholeIntrinsics intrinsics;
  Eigen::Matrix4d camera_to_world = Eigen::Matrix4d::Identity();
};

struct TsdfParams {
  float voxel_size = 0.02f;        // metres, 0.005 .. 0.1
  float truncation_voxels = 4.0f;  // band half-width, in voxels (1 .. 16)
  float depth_min = 0.1f;          // metres; depth outside [min, max] is ignored
  float depth_max = 4.0f;
  float max_weight = 128.0f;       // the running average's weight cap
  uint32_t gc_every_frames = 32;   // free surface-less blocks every N frames; 0: never

  float truncation() const { return truncation_voxels * voxel_size; }
  // Throws std::invalid_argument naming the first parameter out of range.
  void validate() const;
};

// Host mirror of FrameParams in shaders/common/frame.glsl (std430).
struct GpuFrameParams {
  float world_to_camera[12];  // rows of [R | t]
  float camera_to_world[12];
  float fx, fy, cx, cy;
  uint32_t width, height;
  uint32_t depth_pitch;
  float depth_unit;
  float depth_min, depth_max;
  float voxel_size;
  float truncation;
  float inv_block_size;
  float max_weight;
  uint32_t pass_id;
  uint32_t reserved;
  uint32_t table_capacity;
  float inv_fx, inv_fy;
  float inv_truncation;
  uint32_t gc_epoch;
  uint32_t pad[3];
};
static_assert(sizeof(GpuFrameParams) == 192);

// Depth rows on the device are padded to a multiple of 8 pixels.
inline uint32_t depth_pitch_for(uint32_t width) { return (width + 7) / 8 * 8; }

GpuFrameParams make_frame_params(const FusionFrame& frame, const TsdfParams& params, uint32_t pass_id,
                                 uint32_t table_capacity, uint32_t gc_epoch = 0);

// RGB bytes to the RGBA8 words FusionFrame takes.
std::vector<uint32_t> pack_rgba(const uint8_t* rgb, size_t pixels);

}  // namespace semfuse::engine
