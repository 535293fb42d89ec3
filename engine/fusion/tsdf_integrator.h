#pragma once
// TSDF fusion into a SparseVolume, one RGB-D frame at a time, with the
// voxel layers attached to it (engine/fusion/voxel_layer.h) fused from the
// same projection.
//
// Each frame is one submission, planned on the device so the host waits once:
//   allocate   every valid depth ray inserts the blocks it crosses within the
//              truncation band and lists the blocks it touched
//              (fusion/allocate_blocks);
//   assign     new blocks take slots from the free list (map/plan_assign);
//   integrate  TSDF, weight and colour into every touched block
//              (fusion/integrate_tsdf); with layers, the same pass lists the
//              quads whose layer state the frame changes
//              (fusion/integrate_tsdf_layers, engine/fusion/layer_work.h)
//              and each layer's own pass updates them;
//   collect    every N frames, blocks changed since the last collection
//              that hold no surface are freed (fusion/*_blocks).
// The host grows the table and the pool ahead of need. When a frame still
// outgrows them (an insert ran out of probes, or the free list ran dry), the
// counters say so and the host repairs that frame: it grows what was short,
// gives the left-out blocks slots and integrates exactly those. A frame that
// touches more blocks than the layers' work list holds is integrated
// without listing, and listed in a second submission once the list has
// grown.
//
// The touched blocks are the blocks in view that some ray's band reaches;
// blocks the band never reaches would gain nothing but "far" votes.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/fusion/fusion_passes.h"
#include "engine/fusion/fusion_types.h"
#include "engine/fusion/layer_work.h"
#include "engine/fusion/voxel_layer.h"
#include "engine/map/sparse_volume.h"
#include "engine/vk/commands.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/staged_buffer.h"

namespace semfuse::engine {

struct FrameIntegrationStats {
  uint32_t touched_blocks = 0;
  uint32_t new_blocks = 0;
  uint32_t freed_blocks = 0;
  uint32_t repairs = 0;                  // extra submissions this frame needed
  uint32_t rehashes = 0;                 // table rebuilds inside this frame
  uint32_t out_of_range_blocks = 0;      // blocks beyond the coordinate range, skipped
  double host_ms = 0.0;                  // wall time of integrate(), upload to last wait
  uint32_t layer_quads = 0;              // quads of 4 voxels listed for the layers (of a listing in
                                         // chunks, the last chunk's)
  bool layers_deferred = false;          // the list was too small: listed in a second submission
  std::vector<vk::StageTime> gpu_stages; // device time per stage
};

class TsdfIntegrator {
 public:
  // `layers` (not owned, each of `volume`) are fused with every frame.
  // Their bands (VoxelLayer::band_voxels) must agree.
  TsdfIntegrator(vk::Context& context, SparseVolume& volume, const TsdfParams& params,
                 std::vector<VoxelLayer*> layers = {});

  // Fuses `frame` into the TSDF and every layer (each layer's input for the
  // frame staged beforehand).
  FrameIntegrationStats integrate(const FusionFrame& frame);

  // Frees the blocks changed since the last collection that hold no surface
  // now; returns how many.
  uint32_t collect_garbage();

  const TsdfParams& params() const { return params_; }
  uint32_t frames_integrated() const { return frames_; }
  const std::vector<VoxelLayer*>& layers() const { return layers_; }

  // GPU stage times (FrameIntegrationStats::gpu_stages) are measured on
  // frames 1, 1 + n, 1 + 2n, ... (n = 1: every frame; 0: none). They cost a
  // frame about 0.1 ms each stage on lavapipe, so the default samples them.
  void set_timing_every(uint32_t n) { timing_every_ = n; }
  static constexpr uint32_t kDefaultTimingEvery = 8;

 private:
  // (Re)builds the pipelines specialised on the pools' page counts after
  // growing the layers' state to the block pool's capacity.
  void prepare_pipelines();
  void prepare_images(const FusionFrame& frame);
  uint64_t allocation_invocations() const;
  // What every pass of a frame binds: the volume's buffers, the frame's,
  // the layers' list and rows.
  vk::PassResources frame_resources() const;
  fusion_passes::WorkPush work_push(uint32_t first, uint32_t count, bool from_counters) const;
  void record_allocation(vk::CommandRecorder& rec, const GpuFrameParams& params);
  // Integration of work entries [first, first + count) of `work` (or, with
  // `from_counters`, of every touched block), without listing.
  void record_integration(vk::CommandRecorder& rec, const vk::Buffer& work, uint32_t first, uint32_t count,
                          bool from_counters);
  // The frame's integration with layers, planned on the device: the
  // listing pass when the list holds the frame, the plain one otherwise
  // (a deferred frame), then the layers' updates of what was listed.
  void record_layer_integration(vk::CommandRecorder& rec);
  // Listing (with the TSDF update or, `update_tsdf` false, without) of
  // work entries [first, first + count) and the layers' updates, in
  // chunks the list holds.
  void record_listed_range(vk::CommandRecorder& rec, const vk::Buffer& work, uint32_t first, uint32_t count,
                           bool update_tsdf);
  void record_layer_updates(vk::CommandRecorder& rec);
  void record_collection(vk::CommandRecorder& rec);
  void repair(const FusionFrame& frame, MapCounters c, bool list_layers, FrameIntegrationStats& stats);
  // Lists a deferred frame's touched blocks for the layers, after growing
  // the list.
  void list_deferred(uint32_t touched, FrameIntegrationStats& stats);

  vk::Context& context_;
  SparseVolume& volume_;
  TsdfParams params_;
  std::vector<VoxelLayer*> layers_;
  std::unique_ptr<LayerWork> layer_work_;  // with layers only
  float layer_band_ = 0.0f;                 // metres

  bool pipelines_built_ = false;
  PoolAccess pipelines_voxels_ = PoolAccess::Bound;
  PoolAccess pipelines_rows_ = PoolAccess::Bound;
  vk::ComputePipeline allocate_;
  vk::ComputePipeline integrate_[2];         // without, with colour
  vk::ComputePipeline integrate_layers_[2];  // the same, listing the layers' quads
  vk::ComputePipeline list_layers_;          // listing only
  vk::ComputePipeline plan_layers_;
  vk::ComputePipeline plan_layer_update_;
  vk::ComputePipeline plan_collection_;
  vk::ComputePipeline find_surface_;
  vk::ComputePipeline free_empty_;
  vk::ComputePipeline release_empty_;

  vk::StagedBuffer depth_;          // rows padded to depth_pitch_for(width): allocation reads 8 pixels an access
  vk::StagedBuffer pixel_samples_;  // (raw depth, RGBA8) per pixel: integration gathers both in one access
  vk::TexelView pixel_texels_;      // pixel_samples_ as (depth, RGBA) texels, which integration fetches
  vk::Buffer frame_params_;
  uint32_t image_width_ = 0, image_height_ = 0;
  bool has_color_ = false;
  vk::CommandRecorder recorder_;

  uint32_t frames_ = 0;
  uint32_t timing_every_ = kDefaultTimingEvery;
  uint32_t pass_id_ = 0;
  uint32_t gc_epoch_ = 1;
  uint32_t max_touched_ = 0;
  uint32_t max_new_ = 0;
  int32_t free_blocks_ = 0;  // counters.free_count as last read
};

}  // namespace semfuse::engine
