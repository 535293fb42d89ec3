#include "engine/fusion/tsdf_integrator.h"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

using fusion_passes::EpochPush;
using fusion_passes::ReleasePush;
using fusion_passes::WorkPush;

// Pixels per allocation invocation, a run along a row (RUN_LENGTH in
// fusion/allocate_blocks).
constexpr uint32_t kAllocationRun = 32;
// The layers' work items keep pixel indices in 24 bits, this one meaning
// "none" (LAYER_ITEM_NO_PIXEL in shaders/common/layer_work.glsl).
constexpr uint64_t kMaxListedPixels = 0xFFFFFF;
// Specialisation constants of common/tsdf_integration.glsl.
constexpr uint32_t kColorConstant = 1, kUpdateTsdfConstant = 14;
constexpr uint32_t kRowsBlocksPerPageConstant = 11, kRowsAccessConstant = 12;

}  // namespace

TsdfIntegrator::TsdfIntegrator(vk::Context& context, SparseVolume& volume, const TsdfParams& params,
                               std::vector<VoxelLayer*> layers)
    : context_(context), volume_(volume), params_(params), layers_(std::move(layers)), recorder_(context) {
  params_.validate();
  if (std::abs(volume.voxel_size() - params.voxel_size) > 1e-9f) {
    throw std::invalid_argument("the TSDF parameters and the volume disagree on the voxel size");
  }
  for (const VoxelLayer* layer : layers_) {
    if (&layer->volume() != &volume_) throw std::invalid_argument("voxel layer '" + layer->name() + "' of another volume");
    if (layer->band_voxels() != layers_.front()->band_voxels()) {
      throw std::invalid_argument("voxel layers '" + layers_.front()->name() + "' and '" + layer->name() +
                                  "' want different bands");
    }
  }
  if (!layers_.empty()) {
    const float band = layers_.front()->band_voxels();
    layer_band_ = band > 0.0f ? std::min(band * params_.voxel_size, params_.truncation()) : params_.truncation();
    layer_work_ = std::make_unique<LayerWork>(context);
    volume_.attach_layer_rows();  // the layers attach them too
  }
  const std::vector<vk::SpecializationConstant> pool = volume_.voxel_pool_constants();
  allocate_ = vk::ComputePipeline(context, fusion_passes::kAllocateBlocks, pool);
  plan_collection_ = vk::ComputePipeline(context, fusion_passes::kPlanCollection);
  release_empty_ = vk::ComputePipeline(context, fusion_passes::kReleaseEmptyBlocks);
  if (layer_work_) {
    plan_layers_ = vk::ComputePipeline(context, fusion_passes::kPlanLayers);
    plan_layer_update_ = vk::ComputePipeline(context, fusion_passes::kPlanLayerUpdate);
  }
  prepare_pipelines();
  frame_params_ = vk::Buffer(context, sizeof(GpuFrameParams), vk::MemoryUse::Device, "frame params");
  free_blocks_ = static_cast<int32_t>(volume.block_capacity() - volume.live_blocks());
}

void TsdfIntegrator::prepare_pipelines() {
  for (VoxelLayer* layer : layers_) layer->ensure_capacity(volume_.block_capacity());
  const PoolAccess rows = layer_work_ ? volume_.layer_rows()->access() : PoolAccess::Bound;
  if (pipelines_built_ && pipelines_voxels_ == volume_.voxel_access() && pipelines_rows_ == rows) return;
  const std::vector<vk::SpecializationConstant> pool = volume_.voxel_pool_constants();
  for (uint32_t color = 0; color < 2; ++color) {
    std::vector<vk::SpecializationConstant> constants = pool;
    constants.push_back({kColorConstant, color});
    integrate_[color] = vk::ComputePipeline(context_, fusion_passes::kIntegrateTsdf, constants);
    if (layer_work_) {
      constants.push_back({kRowsBlocksPerPageConstant, volume_.layer_rows()->blocks_per_page()});
      constants.push_back({kRowsAccessConstant, static_cast<uint32_t>(rows)});
      integrate_layers_[color] = vk::ComputePipeline(context_, fusion_passes::kIntegrateTsdfLayers, constants);
      if (color == 0) {
        constants.push_back({kUpdateTsdfConstant, 0});
        list_layers_ = vk::ComputePipeline(context_, fusion_passes::kIntegrateTsdfLayers, constants);
      }
    }
  }
  find_surface_ = vk::ComputePipeline(context_, fusion_passes::kFindSurfaceBlocks, pool);
  free_empty_ = vk::ComputePipeline(context_, fusion_passes::kFreeEmptyBlocks, pool);
  pipelines_built_ = true;
  pipelines_voxels_ = volume_.voxel_access();
  pipelines_rows_ = rows;
}

uint64_t TsdfIntegrator::allocation_invocations() const {
  return uint64_t((image_width_ + kAllocationRun - 1) / kAllocationRun) * image_height_;
}

void TsdfIntegrator::prepare_images(const FusionFrame& frame) {
  if (frame.width == 0 || frame.height == 0 || frame.depth == nullptr) {
    throw std::invalid_argument("fusion frame has no depth image");
  }
  const uint64_t pixels = uint64_t(frame.width) * frame.height;
  const uint32_t pitch = depth_pitch_for(frame.width);
  if (frame.width != image_width_ || frame.height != image_height_) {
    depth_ = vk::StagedBuffer(context_, uint64_t(pitch) * frame.height * sizeof(uint16_t), "depth image");
    std::memset(depth_.host_data(), 0, depth_.size());  // the row padding stays zero: no depth
    pixel_texels_ = vk::TexelView();  // the view goes before its buffer
    pixel_samples_ = vk::StagedBuffer(context_, pixels * 2 * sizeof(uint32_t), "depth and color samples");
    pixel_texels_ = vk::TexelView(context_, pixel_samples_.device(), VK_FORMAT_R32G32_UINT, 2 * sizeof(uint32_t));
    image_width_ = frame.width;
    image_height_ = frame.height;
  }
  auto* depth = static_cast<uint16_t*>(depth_.host_data());
  if (pitch == frame.width) {
    std::memcpy(depth, frame.depth, pixels * sizeof(uint16_t));
  } else {
    for (uint32_t v = 0; v < frame.height; ++v) {
      std::memcpy(depth + size_t(v) * pitch, frame.depth + size_t(v) * frame.width, frame.width * sizeof(uint16_t));
    }
  }
  has_color_ = frame.rgba != nullptr;
  auto* samples = static_cast<uint32_t*>(pixel_samples_.host_data());
  for (uint64_t i = 0; i < pixels; ++i) {
    samples[2 * i] = frame.depth[i];
    samples[2 * i + 1] = has_color_ ? frame.rgba[i] : 0u;
  }
}

vk::PassResources TsdfIntegrator::frame_resources() const {
  vk::PassResources r = volume_.resources();
  r.set("FrameBlock", frame_params_.whole()).set("DepthImage", depth_.device().whole());
  r.set("pixel_texels", pixel_texels_.binding());
  if (layer_work_) r.set("LayerWork", layer_work_->list().whole());
  return r;
}

WorkPush TsdfIntegrator::work_push(uint32_t first, uint32_t count, bool from_counters) const {
  return WorkPush{first, count, from_counters ? 1u : 0u, layer_band_};
}

void TsdfIntegrator::record_allocation(vk::CommandRecorder& rec, const GpuFrameParams& params) {
  rec.update(frame_params_, &params, sizeof(params));
  volume_.record_reset_pass_counters(rec);
  rec.barrier();
  rec.mark("allocate");
  rec.dispatch(allocate_, frame_resources(), vk::grid_for(context_, allocation_invocations(), 64));
  rec.barrier();
}

void TsdfIntegrator::record_integration(vk::CommandRecorder& rec, const vk::Buffer& work, uint32_t first,
                                        uint32_t count, bool from_counters) {
  rec.mark("integrate");
  vk::PassResources r = frame_resources();
  r.set("Work", work.whole());
  const vk::ComputePipeline& pipeline = integrate_[has_color_ ? 1 : 0];
  const WorkPush push = work_push(first, count, from_counters);
  if (from_counters) {
    rec.dispatch_indirect(pipeline, r, push, volume_.counters(), offsetof(MapCounters, integrate_args));
  } else {
    rec.dispatch(pipeline, r, push, vk::grid_for(context_, count, 1));
  }
  rec.barrier();
}

void TsdfIntegrator::record_layer_integration(vk::CommandRecorder& rec) {
  vk::PassResources r = frame_resources();
  r.set("Work", volume_.touched_entries().whole());
  const vk::Buffer& list = layer_work_->list();
  const WorkPush push = work_push(0, 0, true);
  rec.mark("integrate");
  rec.dispatch(plan_layers_, r, vk::Grid{1, 1, 1});
  rec.barrier();
  // One of the two gets the frame's workgroups, the other none.
  rec.dispatch_indirect(integrate_layers_[has_color_ ? 1 : 0], r, push, list, offsetof(LayerWorkHeader, list_args));
  rec.barrier();
  rec.dispatch_indirect(integrate_[has_color_ ? 1 : 0], r, push, list, offsetof(LayerWorkHeader, geometry_args));
  rec.barrier();
  record_layer_updates(rec);
}

void TsdfIntegrator::record_layer_updates(vk::CommandRecorder& rec) {
  const vk::PassResources r = frame_resources();
  // The plan's time goes to the first layer's stage.
  rec.mark(layers_.front()->name());
  rec.dispatch(plan_layer_update_, r, vk::Grid{1, 1, 1});
  rec.barrier();
  LayerUpdate update{r, &layer_work_->list(), offsetof(LayerWorkHeader, update_args)};
  for (VoxelLayer* layer : layers_) {
    if (layer != layers_.front()) rec.mark(layer->name());
    layer->record_update(rec, update);
    rec.barrier();
  }
}

void TsdfIntegrator::record_listed_range(vk::CommandRecorder& rec, const vk::Buffer& work, uint32_t first,
                                         uint32_t count, bool update_tsdf) {
  vk::PassResources r = frame_resources();
  r.set("Work", work.whole());
  const uint32_t chunk = layer_work_->capacity_blocks();
  for (uint32_t done = 0; done < count; done += chunk) {
    const uint32_t n = std::min(chunk, count - done);
    // The list starts empty for each chunk (item_count, lost_items).
    rec.fill(layer_work_->list(), 0, 0, 2 * sizeof(uint32_t));
    rec.barrier();
    rec.mark("integrate");
    const vk::ComputePipeline& pipeline = update_tsdf ? integrate_layers_[has_color_ ? 1 : 0] : list_layers_;
    rec.dispatch(pipeline, r, work_push(first + done, n, false), vk::grid_for(context_, n, 1));
    rec.barrier();
    record_layer_updates(rec);
  }
}

void TsdfIntegrator::record_collection(vk::CommandRecorder& rec) {
  rec.mark("collect");
  const auto& counters = volume_.counters();
  const vk::PassResources r = volume_.resources();
  rec.dispatch(plan_collection_, r, vk::Grid{1, 1, 1});
  rec.barrier();
  const EpochPush epoch{gc_epoch_};
  rec.dispatch_indirect(find_surface_, r, epoch, counters, offsetof(MapCounters, collect_args));
  rec.barrier();
  rec.dispatch_indirect(free_empty_, r, epoch, counters, offsetof(MapCounters, collect_args));
  rec.barrier();
  rec.dispatch_indirect(release_empty_, r, ReleasePush{gc_epoch_, volume_.hash_capacity()}, counters,
                        offsetof(MapCounters, release_args));
  rec.barrier();
  // The candidate list starts over for the next epoch.
  rec.fill(counters, 0, offsetof(MapCounters, gc_candidates), sizeof(uint32_t));
  rec.barrier();
  ++gc_epoch_;
}

FrameIntegrationStats TsdfIntegrator::integrate(const FusionFrame& frame) {
  const Stopwatch clock;
  if (!frame.camera_to_world.allFinite()) {
    throw std::invalid_argument("fusion frame has a pose with inf or NaN entries");
  }
  const bool layers = layer_work_ != nullptr;
  if (layers) {
    if (uint64_t(frame.width) * frame.height >= kMaxListedPixels) {
      throw std::invalid_argument("voxel layers fuse frames of fewer than " + std::to_string(kMaxListedPixels) +
                                  " pixels; this one has " + std::to_string(uint64_t(frame.width) * frame.height));
    }
    for (const VoxelLayer* layer : layers_) layer->check_frame(frame);
  }
  FrameIntegrationStats stats;
  prepare_images(frame);
  // Make room ahead so repairs stay rare: a frame rarely touches or creates
  // twice as many blocks as any before it. The layers' work list likewise
  // (from a small one: the first frame of a volume is listed after it is
  // integrated).
  volume_.reserve_table_entries(std::max<uint32_t>(2 * max_touched_, 1024));
  free_blocks_ = volume_.reserve_headroom(std::max<uint32_t>(2 * max_new_, 256), free_blocks_);
  if (layers) layer_work_->reserve(std::max<uint32_t>(2 * max_touched_, 64));
  prepare_pipelines();

  ++frames_;
  const bool collect = params_.gc_every_frames > 0 && frames_ % params_.gc_every_frames == 0;
  recorder_.set_timing(timing_every_ > 0 && (frames_ - 1) % timing_every_ == 0);
  const GpuFrameParams params = make_frame_params(frame, params_, ++pass_id_, volume_.hash_capacity(), gc_epoch_);
  recorder_.begin();
  recorder_.mark("upload");
  depth_.record_upload(recorder_, depth_.size());
  pixel_samples_.record_upload(recorder_, pixel_samples_.size());
  for (const VoxelLayer* layer : layers_) layer->record_upload(recorder_);
  record_allocation(recorder_, params);
  recorder_.mark("assign");
  volume_.record_plan_and_assign(recorder_);
  if (layers) {
    record_layer_integration(recorder_);
  } else {
    record_integration(recorder_, volume_.touched_entries(), 0, 0, true);
  }
  if (collect) record_collection(recorder_);
  volume_.record_counters_readback(recorder_);
  if (layers) layer_work_->record_header_readback(recorder_);
  recorder_.submit_and_wait();
  vk::add_stage_times(stats.gpu_stages, recorder_.stage_times());
  if (layers) {
    const LayerWorkHeader header = layer_work_->header();
    stats.layer_quads = header.item_count;
    stats.layers_deferred = header.deferred != 0;
  }

  const MapCounters c = volume_.last_counters();
  if (c.ray_overflows != 0) {
    // Rays within 75 degrees of the optical axis of a rigid pose never do
    // (host/scan/camera_checks.h keeps the scans' frames so).
    throw std::invalid_argument("allocation: " + std::to_string(c.ray_overflows) +
                                " rays crossed more blocks than one walk takes: rays more than 75 degrees off the "
                                "optical axis (intrinsics that do not fit the image?) or a pose that is not rigid");
  }
  stats.out_of_range_blocks = c.out_of_range;
  stats.touched_blocks = c.touched_count;
  stats.new_blocks = c.new_count;
  stats.freed_blocks = c.freed_count;
  volume_.note_inserted(c.new_count);
  if (collect) volume_.note_freed(c.freed_count);
  free_blocks_ = c.free_count;
  // Collection ran before any repair: repaired blocks become candidates of
  // the next epoch, which is when they would have been checked anyway. A
  // deferred frame's repaired blocks are listed with the rest afterwards.
  if (c.probe_overflows != 0 || c.assigned_count < c.new_count) {
    repair(frame, c, layers && !stats.layers_deferred, stats);
  }
  if (stats.layers_deferred) list_deferred(stats.touched_blocks, stats);
  max_touched_ = std::max(max_touched_, stats.touched_blocks);
  max_new_ = std::max(max_new_, stats.new_blocks);
  stats.host_ms = clock.elapsed_ms();
  return stats;
}

void TsdfIntegrator::list_deferred(uint32_t touched, FrameIntegrationStats& stats) {
  layer_work_->reserve(touched);
  recorder_.begin();
  record_listed_range(recorder_, volume_.touched_entries(), 0, touched, false);
  layer_work_->record_header_readback(recorder_);
  recorder_.submit_and_wait();
  vk::add_stage_times(stats.gpu_stages, recorder_.stage_times());
  ++stats.repairs;
  stats.layer_quads += layer_work_->header().item_count;
}

void TsdfIntegrator::repair(const FusionFrame& frame, MapCounters c, bool list_layers, FrameIntegrationStats& stats) {
  // Blocks left out so far: pending entries [first, first + count) have no
  // slot and were not integrated.
  uint32_t first = c.assigned_count;
  uint32_t count = c.new_count - c.assigned_count;
  while (c.probe_overflows != 0) {
    // Inserts ran out of probes: rebuild the table larger (entries without a
    // slot go back on the pending list) and walk this frame's rays again;
    // blocks already present are found, the missing ones are inserted.
    if (++stats.rehashes > 8) throw std::runtime_error("the block hash table keeps overflowing");
    volume_.rehash(volume_.hash_capacity() * 2);
    const uint32_t carried = volume_.last_counters().new_count;
    const GpuFrameParams params = make_frame_params(frame, params_, ++pass_id_, volume_.hash_capacity(), gc_epoch_);
    recorder_.begin();
    recorder_.update(frame_params_, &params, sizeof(params));
    // Keep new_count (the carried entries) and reset the rest of the pass.
    recorder_.fill(volume_.counters(), 0, offsetof(MapCounters, touched_count),
                   offsetof(MapCounters, assigned_count) - offsetof(MapCounters, touched_count));
    recorder_.barrier();
    recorder_.mark("allocate");
    recorder_.dispatch(allocate_, frame_resources(), vk::grid_for(context_, allocation_invocations(), 64));
    volume_.record_counters_readback(recorder_);
    recorder_.submit_and_wait();
    vk::add_stage_times(stats.gpu_stages, recorder_.stage_times());
    ++stats.repairs;
    c = volume_.last_counters();
    stats.touched_blocks = c.touched_count;  // the rerun lists every block the frame touches
    const uint32_t inserted = c.new_count - carried;
    volume_.note_inserted(inserted);
    stats.new_blocks += inserted;
    first = 0;
    count = c.new_count;
    free_blocks_ = c.free_count;
  }
  if (count == 0) return;
  free_blocks_ = volume_.reserve_free_blocks(count, free_blocks_);
  prepare_pipelines();
  recorder_.begin();
  recorder_.mark("assign");
  volume_.record_assign_pending(recorder_, first, count, free_blocks_);
  if (list_layers) {
    record_listed_range(recorder_, volume_.pending_entries(), first, count, true);
    layer_work_->record_header_readback(recorder_);
  } else {
    record_integration(recorder_, volume_.pending_entries(), first, count, false);
  }
  volume_.record_counters_readback(recorder_);
  recorder_.submit_and_wait();
  vk::add_stage_times(stats.gpu_stages, recorder_.stage_times());
  ++stats.repairs;
  if (list_layers) stats.layer_quads += layer_work_->header().item_count;
  free_blocks_ = volume_.last_counters().free_count;
}

uint32_t TsdfIntegrator::collect_garbage() {
  recorder_.begin();
  volume_.record_reset_pass_counters(recorder_);
  recorder_.barrier();
  record_collection(recorder_);
  volume_.record_counters_readback(recorder_);
  recorder_.submit_and_wait();
  const MapCounters c = volume_.last_counters();
  volume_.note_freed(c.freed_count);
  free_blocks_ = c.free_count;
  return c.freed_count;
}

}  // namespace semfuse::engine
