#pragma once
// TSDF fusion into a SparseVolume, one RGB-D frame at a time.
//
// Each frame is one submission, planned on the device so the host waits once:
//   allocate   every valid depth ray inserts the blocks it crosses within the
//              truncation band and lists the blocks it touched
//              (fusion/allocate_blocks);
//   assign     new blocks take slots from the free list (map/plan_assign);
//   integrate  TSDF, weight and colour into every touched block
//              (fusion/integrate_tsdf);
//   collect    every N frames, blocks changed since the last collection
//              that hold no surface are freed (fusion/*_blocks).
// The host grows the table and the pool ahead of need. When a frame still
// outgrows them (an insert ran out of probes, or the free list ran dry), the
// counters say so and the host repairs that frame: it grows what was short,
// gives the left-out blocks slots and integrates exactly those.
//
// The touched blocks are the blocks in view that some ray's band reaches;
// blocks the band never reaches would gain nothing but "far" votes.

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
  uint32_t repairs = 0;                  // extra submissions this frame needed
  uint32_t rehashes = 0;                 // table rebuilds inside this frame
  uint32_t out_of_range_blocks = 0;      // blocks beyond the coordinate range, skipped
  double host_ms = 0.0;                  // wall time of integrate(), upload to last wait
  uint32_t semantic_quads = 0;           // quads of 4 voxels the listed semantic update changed
  std::vector<vk::StageTime> gpu_stages; // device time per stage
};

class SemanticFusion;

class TsdfIntegrator {
 public:
  TsdfIntegrator(vk::Context& context, SparseVolume& volume, const TsdfParams& params);

  FrameIntegrationStats integrate(const FusionFrame& frame);
  // The same, fusing the class confidences `semantics` holds for this frame
  // (SemanticFusion::stage) in the same pass, from the same projection: a
  // voxel's TSDF and semantic updates read the same pixel.
  FrameIntegrationStats integrate(const FusionFrame& frame, SemanticFusion& semantics);

  // Frees the blocks changed since the last collection that hold no surface
  // now; returns how many.
  uint32_t collect_garbage();

  const TsdfParams& params() const { return params_; }
  uint32_t frames_integrated() const { return frames_; }

  // GPU stage times (FrameIntegrationStats::gpu_stages) are measured on
  // frames 1, 1 + n, 1 + 2n, ... (n = 1: every frame; 0: none). They cost a
  // frame about 0.1 ms each stage on lavapipe, so the default samples them.
  void set_timing_every(uint32_t n) { timing_every_ = n; }
  static constexpr uint32_t kDefaultTimingEvery = 8;

 private:
  FrameIntegrationStats run(const FusionFrame& frame, SemanticFusion* semantics);
  // (Re)builds the pipelines specialised on the voxel pool's page count
  // (and, fusing semantics, on the semantic pool's), after growing the
  // semantic pool to the block pool's capacity.
  void build_voxel_pipelines();
  // The integration pass: geometry only; fusing semantics in place; listing
  // the quads whose semantics change, for the update pass.
  enum class IntegrationForm { Geometry, FuseSemantics, ListSemantics };
  void build_integration_pipelines(vk::ComputePipeline (&out)[2], IntegrationForm form);
  std::vector<vk::BufferRange> integration_buffers(IntegrationForm form, const vk::Buffer& work) const;
  // The bindings of common/semantic_update.glsl, shared by the in-place
  // integration pass and fusion/update_semantics: the semantic pages, the
  // staged pixel records, the pages' texel views.
  std::vector<vk::BufferRange> semantic_update_buffers() const;
  // The integration passes' push constants (common/tsdf_integration.glsl).
  struct WorkPush {
    uint32_t first;
    uint32_t count;
    uint32_t from_counters;
    float semantic_band;  // metres; read only by the semantic forms
  };
  WorkPush work_push(uint32_t first, uint32_t count, bool from_counters) const;
  void prepare_images(const FusionFrame& frame);
  uint64_t allocation_invocations() const;
  void record_allocation(vk::CommandRecorder& rec, const GpuFrameParams& params);
  void record_integration(vk::CommandRecorder& rec, const vk::Buffer& work, uint32_t first, uint32_t count,
                          bool from_counters);
  // Semantic fusion of the touched blocks: the listing integration pass
  // (or, for a frame the list cannot hold, the in-place one), then the
  // update of the listed quads.
  void record_semantic_integration(vk::CommandRecorder& rec);
  void record_collection(vk::CommandRecorder& rec);
  void repair(const FusionFrame& frame, MapCounters c, FrameIntegrationStats& stats);

  vk::Context& context_;
  SparseVolume& volume_;
  TsdfParams params_;

  uint32_t pipelines_page_count_ = 0;
  vk::ComputePipeline allocate_;
  vk::ComputePipeline integrate_[2];  // without, with colour
  // With semantic fusion in the pass: without, with colour.
  vk::ComputePipeline integrate_semantic_[2];
  vk::ComputePipeline list_semantic_[2];  // listing the quads to update: without, with colour
  vk::ComputePipeline update_semantics_;
  vk::ComputePipeline plan_semantics_;
  vk::ComputePipeline plan_semantic_update_;
  uint32_t semantic_pipelines_pages_ = 0;  // semantic pages they were built for (0: none)
  uint32_t semantic_pipelines_voxel_pages_ = 0;
  SemanticFusion* semantics_ = nullptr;   // during run() only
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
