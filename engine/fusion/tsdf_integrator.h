#pragma once
// TSDF fusion into a SparseVolume, one RGB-D frame at a time.
//
// Per frame, two submissions:
//   1. upload the images; allocate: every valid depth ray inserts the blocks
//      it crosses within the truncation band and lists the blocks it touched
//      (fusion/allocate_blocks);
//   -- the host reads the counters, rehashes a too-full table and repeats
//      the allocation if an insert ran out of probes, and grows the pool to
//      fit the new blocks;
//   2. give the new blocks slots, integrate TSDF, weight and colour into
//      every touched block (fusion/integrate_tsdf), and every N frames free
//      the blocks that hold no surface (fusion/free_empty_blocks).
// The touched blocks are exactly the blocks in view that a ray's band
// reaches: blocks the band never reaches would only gain "far" votes.

#include <cstdint>
#include <string>
#include <vector>

#include "engine/fusion/fusion_types.h"
#include "engine/map/sparse_volume.h"
#include "engine/vk/commands.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/staged_buffer.h"

namespace semfuse::engine {

struct FrameIntegrationStats {
  uint32_t touched_blocks = 0;
  uint32_t new_blocks = 0;
  uint32_t freed_blocks = 0;
  uint32_t rehashes = 0;                 // table rebuilds this frame
  uint32_t out_of_range_blocks = 0;      // blocks beyond the coordinate range, skipped
  double host_ms = 0.0;                  // wall time of integrate(), upload to last wait
  std::vector<vk::StageTime> gpu_stages; // device time per stage
};

class TsdfIntegrator {
 public:
  TsdfIntegrator(vk::Context& context, SparseVolume& volume, const TsdfParams& params);

  FrameIntegrationStats integrate(const FusionFrame& frame);

  // Frees every block that holds no surface now; returns how many.
  uint32_t collect_garbage();

  const TsdfParams& params() const { return params_; }
  uint32_t frames_integrated() const { return frames_; }

 private:
  void prepare_images(const FusionFrame& frame);
  void record_allocation(vk::CommandRecorder& rec, const GpuFrameParams& params, bool reset_counters);
  void record_collection(vk::CommandRecorder& rec);

  vk::Context& context_;
  SparseVolume& volume_;
  TsdfParams params_;

  vk::ComputePipeline allocate_;
  vk::ComputePipeline integrate_;
  vk::ComputePipeline collect_;

  vk::StagedBuffer depth_;
  vk::StagedBuffer color_;
  vk::Buffer frame_params_;
  uint32_t image_width_ = 0, image_height_ = 0;
  vk::CommandRecorder recorder_;

  uint32_t frames_ = 0;
  uint32_t pass_id_ = 0;
  uint32_t max_touched_ = 0;
};

}  // namespace semfuse::engine
