#include "engine/fusion/tsdf_integrator.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/fusion/semantic_fusion.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

// Pixels per allocation invocation, a run along a row (RUN_LENGTH in
// fusion/allocate_blocks).
constexpr uint32_t kAllocationRun = 32;
// Frames with fewer pixels list their semantic quads (SEMANTIC_ITEM_NO_PIXEL
// in shaders/common/semantic_work.glsl).
constexpr uint64_t kMaxListedPixels = 0xFFFFFF;

struct EpochPush {
  uint32_t epoch;
};
struct ReleasePush {
  uint32_t epoch;
  uint32_t table_capacity;
};

using vk::BindingDesc;
using vk::BindingKind;

const BindingDesc kStorage{BindingKind::Storage, 1};
const BindingDesc kUniform{BindingKind::Uniform, 1};
const BindingDesc kUniformTexel{BindingKind::UniformTexel, 1};
const BindingDesc kVoxelPages{BindingKind::Storage, kMaxVoxelPages};
const BindingDesc kSemanticPages{BindingKind::Storage, kMaxSemanticPages};
const BindingDesc kSemanticTexels{BindingKind::UniformTexel, kMaxSemanticPages};
// The bindings of common/semantic_update.glsl (TsdfIntegrator::semantic_update_buffers).
const std::array<BindingDesc, 3> kSemanticUpdateBindings = {kSemanticPages, kUniformTexel, kSemanticTexels};

// Binding ranges in order, the voxel pages spliced in where `pages` is.
std::vector<vk::BufferRange> with_pages(std::initializer_list<vk::BufferRange> before,
                                        const std::array<vk::BufferRange, kMaxVoxelPages>& pages,
                                        std::initializer_list<vk::BufferRange> after) {
  std::vector<vk::BufferRange> out(before);
  out.insert(out.end(), pages.begin(), pages.end());
  out.insert(out.end(), after);
  return out;
}

}  // namespace

TsdfIntegrator::TsdfIntegrator(vk::Context& context, SparseVolume& volume, const TsdfParams& params)
    : context_(context), volume_(volume), params_(params), recorder_(context) {
  params_.validate();
  if (std::abs(volume.voxel_size() - params.voxel_size) > 1e-9f) {
    throw std::invalid_argument("the TSDF parameters and the volume disagree on the voxel size");
  }
  auto make = [&](const char* shader, std::vector<BindingDesc> bindings, uint32_t push_bytes) {
    return vk::ComputePipeline(context, {shader, std::move(bindings), push_bytes, {{0, volume.blocks_per_page()}}});
  };
  allocate_ = make("fusion/allocate_blocks", {kStorage, kStorage, kUniform, kStorage, kStorage, kStorage}, 0);
  plan_collection_ = make("fusion/plan_collection", {kStorage}, 0);
  release_empty_ = make("fusion/release_empty_blocks", vk::storage_bindings(5), sizeof(ReleasePush));
  plan_semantics_ = make("fusion/plan_semantics", vk::storage_bindings(2), 0);
  plan_semantic_update_ = make("fusion/plan_semantic_update", vk::storage_bindings(1), 0);
  build_voxel_pipelines();
  frame_params_ = vk::Buffer(context, sizeof(GpuFrameParams), vk::MemoryUse::Device, "frame params");
  free_blocks_ = static_cast<int32_t>(volume.block_capacity() - volume.live_blocks());
}

// The integration pass of `form` without and with colour: the geometry
// bindings, then the voxel pages' texel views (geometry, listing), the
// semantic pool's bindings and the work list, with their constants.
void TsdfIntegrator::build_integration_pipelines(vk::ComputePipeline (&out)[2], IntegrationForm form) {
  static constexpr const char* kShaders[] = {"fusion/integrate_tsdf", "fusion/integrate_tsdf_semantics",
                                             "fusion/integrate_tsdf_list_semantics"};
  const BindingDesc voxel_texels{BindingKind::UniformTexel, kMaxVoxelPages};
  std::vector<BindingDesc> bindings = {kStorage, kVoxelPages, kUniform, kUniformTexel,
                                       kStorage, kStorage,    kStorage, kStorage};
  std::vector<vk::SpecializationConstant> semantic_constants;
  switch (form) {
    case IntegrationForm::Geometry:
      bindings.push_back(voxel_texels);
      break;
    case IntegrationForm::FuseSemantics:
      bindings.insert(bindings.end(), kSemanticUpdateBindings.begin(), kSemanticUpdateBindings.end());
      semantic_constants = semantics_->integration_constants();
      break;
    case IntegrationForm::ListSemantics:
      bindings.insert(bindings.end(), {voxel_texels, kSemanticPages, kStorage});
      semantic_constants = semantics_->pool_constants();
      break;
  }
  for (uint32_t color = 0; color < 2; ++color) {
    std::vector<vk::SpecializationConstant> constants = volume_.voxel_pool_constants();
    constants.push_back({1, color});
    constants.insert(constants.end(), semantic_constants.begin(), semantic_constants.end());
    out[color] = vk::ComputePipeline(
        context_, {kShaders[static_cast<int>(form)], bindings, sizeof(WorkPush), constants});
  }
}

void TsdfIntegrator::build_voxel_pipelines() {
  if (semantics_) {
    semantics_->ensure_capacity();
    if (semantic_pipelines_pages_ != semantics_->page_count() ||
        semantic_pipelines_voxel_pages_ != volume_.page_count()) {
      build_integration_pipelines(integrate_semantic_, IntegrationForm::FuseSemantics);
      build_integration_pipelines(list_semantic_, IntegrationForm::ListSemantics);
      std::vector<BindingDesc> update_bindings(kSemanticUpdateBindings.begin(), kSemanticUpdateBindings.end());
      update_bindings.push_back(kStorage);  // the work list
      update_semantics_ = vk::ComputePipeline(
          context_, {"fusion/update_semantics", update_bindings, 0, semantics_->integration_constants()});
      semantic_pipelines_pages_ = semantics_->page_count();
      semantic_pipelines_voxel_pages_ = volume_.page_count();
    }
  }
  if (pipelines_page_count_ == volume_.page_count()) return;
  const std::vector<vk::SpecializationConstant> pool = volume_.voxel_pool_constants();
  build_integration_pipelines(integrate_, IntegrationForm::Geometry);
  find_surface_ = vk::ComputePipeline(
      context_, {"fusion/find_surface_blocks", {kVoxelPages, kStorage, kStorage, kStorage}, sizeof(EpochPush), pool});
  free_empty_ = vk::ComputePipeline(
      context_, {"fusion/free_empty_blocks", {kVoxelPages, kStorage, kStorage, kStorage}, sizeof(EpochPush), pool});
  pipelines_page_count_ = volume_.page_count();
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

void TsdfIntegrator::record_allocation(vk::CommandRecorder& rec, const GpuFrameParams& params) {
  rec.update(frame_params_, &params, sizeof(params));
  volume_.record_reset_pass_counters(rec);
  rec.barrier();
  rec.mark("allocate");
  rec.dispatch(allocate_,
               {volume_.hash_table().whole(), volume_.counters().whole(), frame_params_.whole(),
                depth_.device().whole(), volume_.pending_entries().whole(), volume_.touched_entries().whole()},
               nullptr, 0, vk::grid_for(context_, allocation_invocations(), 64));
  rec.barrier();
}

std::vector<vk::BufferRange> TsdfIntegrator::integration_buffers(IntegrationForm form, const vk::Buffer& work) const {
  std::vector<vk::BufferRange> buffers =
      with_pages({volume_.hash_table().whole()}, volume_.voxel_page_ranges(),
                 {frame_params_.whole(), pixel_texels_.binding(), work.whole(), volume_.counters().whole(),
                  volume_.slot_records().whole(), volume_.collection_candidates().whole()});
  const auto& voxel_texels = volume_.voxel_page_texel_ranges();
  switch (form) {
    case IntegrationForm::Geometry:
      buffers.insert(buffers.end(), voxel_texels.begin(), voxel_texels.end());
      break;
    case IntegrationForm::FuseSemantics: {
      const std::vector<vk::BufferRange> update = semantic_update_buffers();
      buffers.insert(buffers.end(), update.begin(), update.end());
      break;
    }
    case IntegrationForm::ListSemantics:
      buffers.insert(buffers.end(), voxel_texels.begin(), voxel_texels.end());
      buffers.insert(buffers.end(), semantics_->page_ranges().begin(), semantics_->page_ranges().end());
      buffers.push_back(semantics_->work().whole());
      break;
  }
  return buffers;
}

std::vector<vk::BufferRange> TsdfIntegrator::semantic_update_buffers() const {
  std::vector<vk::BufferRange> buffers(semantics_->page_ranges().begin(), semantics_->page_ranges().end());
  buffers.push_back(semantics_->staged_pixels());
  buffers.insert(buffers.end(), semantics_->page_texel_ranges().begin(), semantics_->page_texel_ranges().end());
  return buffers;
}

TsdfIntegrator::WorkPush TsdfIntegrator::work_push(uint32_t first, uint32_t count, bool from_counters) const {
  return WorkPush{first, count, from_counters ? 1u : 0u, semantics_ ? semantics_->band_metres(params_) : 0.0f};
}

void TsdfIntegrator::record_integration(vk::CommandRecorder& rec, const vk::Buffer& work, uint32_t first,
                                        uint32_t count, bool from_counters) {
  rec.mark("integrate");
  const IntegrationForm form = semantics_ ? IntegrationForm::FuseSemantics : IntegrationForm::Geometry;
  const std::vector<vk::BufferRange> buffers = integration_buffers(form, work);
  const vk::ComputePipeline& pipeline = (semantics_ ? integrate_semantic_ : integrate_)[has_color_ ? 1 : 0];
  const WorkPush push = work_push(first, count, from_counters);
  if (from_counters) {
    rec.dispatch_indirect(pipeline, buffers, push, volume_.counters(), offsetof(MapCounters, integrate_args));
  } else {
    rec.dispatch(pipeline, buffers, push, vk::grid_for(context_, count, 1));
  }
  rec.barrier();
}

void TsdfIntegrator::record_semantic_integration(vk::CommandRecorder& rec) {
  const vk::Buffer& list = semantics_->work();
  const vk::Buffer& touched = volume_.touched_entries();
  const WorkPush push = work_push(0, 0, true);
  rec.mark("integrate");
  rec.dispatch(plan_semantics_, {volume_.counters().whole(), list.whole()}, nullptr, 0, vk::Grid{1, 1, 1});
  rec.barrier();
  // One of the two gets the frame's workgroups, the other none.
  rec.dispatch_indirect(list_semantic_[has_color_ ? 1 : 0], integration_buffers(IntegrationForm::ListSemantics, touched),
                        push, list, offsetof(SemanticWorkHeader, list_args));
  rec.barrier();
  rec.dispatch_indirect(integrate_semantic_[has_color_ ? 1 : 0],
                        integration_buffers(IntegrationForm::FuseSemantics, touched), push, list,
                        offsetof(SemanticWorkHeader, inplace_args));
  rec.barrier();
  rec.mark("semantics");
  rec.dispatch(plan_semantic_update_, {list.whole()}, nullptr, 0, vk::Grid{1, 1, 1});
  rec.barrier();
  std::vector<vk::BufferRange> buffers = semantic_update_buffers();
  buffers.push_back(list.whole());
  rec.dispatch_indirect(update_semantics_, buffers, nullptr, 0, list, offsetof(SemanticWorkHeader, update_args));
  rec.barrier();
}

void TsdfIntegrator::record_collection(vk::CommandRecorder& rec) {
  rec.mark("collect");
  const auto& counters = volume_.counters();
  const auto& slots = volume_.slot_records();
  const auto& candidates = volume_.collection_candidates();
  rec.dispatch(plan_collection_, {counters.whole()}, nullptr, 0, vk::Grid{1, 1, 1});
  rec.barrier();
  const EpochPush epoch{gc_epoch_};
  const std::vector<vk::BufferRange> buffers =
      with_pages({}, volume_.voxel_page_ranges(), {counters.whole(), slots.whole(), candidates.whole()});
  rec.dispatch_indirect(find_surface_, buffers, epoch, counters, offsetof(MapCounters, collect_args));
  rec.barrier();
  rec.dispatch_indirect(free_empty_, buffers, epoch, counters, offsetof(MapCounters, collect_args));
  rec.barrier();
  const ReleasePush release{gc_epoch_, volume_.hash_capacity()};
  rec.dispatch_indirect(release_empty_,
                        {volume_.hash_table().whole(), counters.whole(), slots.whole(), candidates.whole(),
                         volume_.free_slots().whole()},
                        release, counters, offsetof(MapCounters, release_args));
  rec.barrier();
  // The candidate list starts over for the next epoch.
  rec.fill(counters, 0, offsetof(MapCounters, gc_candidates), sizeof(uint32_t));
  rec.barrier();
  ++gc_epoch_;
}

FrameIntegrationStats TsdfIntegrator::integrate(const FusionFrame& frame) { return run(frame, nullptr); }

FrameIntegrationStats TsdfIntegrator::integrate(const FusionFrame& frame, SemanticFusion& semantics) {
  if (&semantics.volume() != &volume_) throw std::invalid_argument("semantic fusion of another volume");
  if (semantics.staged_width() != frame.width || semantics.staged_height() != frame.height) {
    throw std::invalid_argument("semantic fusion: the staged semantics are " + std::to_string(semantics.staged_width()) +
                                "x" + std::to_string(semantics.staged_height()) + ", the frame is " +
                                std::to_string(frame.width) + "x" + std::to_string(frame.height));
  }
  return run(frame, &semantics);
}

FrameIntegrationStats TsdfIntegrator::run(const FusionFrame& frame, SemanticFusion* semantics) {
  const Stopwatch clock;
  if (!frame.camera_to_world.allFinite()) {
    throw std::invalid_argument("fusion frame has a pose with inf or NaN entries");
  }
  // The semantic state is attached for this frame only.
  struct Attach {
    SemanticFusion*& slot;
    ~Attach() { slot = nullptr; }
  } attach{semantics_};
  semantics_ = semantics;
  FrameIntegrationStats stats;
  prepare_images(frame);
  // Make room ahead so repairs stay rare: a frame rarely touches or creates
  // twice as many blocks as any before it.
  volume_.reserve_table_entries(std::max<uint32_t>(2 * max_touched_, 1024));
  free_blocks_ = volume_.reserve_headroom(std::max<uint32_t>(2 * max_new_, 256), free_blocks_);
  // The semantic work list likewise (from a small one: the first frame of
  // a volume fuses its semantics in place).
  if (semantics_) semantics_->reserve_work(std::max<uint32_t>(2 * max_touched_, 64));
  build_voxel_pipelines();

  ++frames_;
  const bool collect = params_.gc_every_frames > 0 && frames_ % params_.gc_every_frames == 0;
  recorder_.set_timing(timing_every_ > 0 && (frames_ - 1) % timing_every_ == 0);
  const GpuFrameParams params = make_frame_params(frame, params_, ++pass_id_, volume_.hash_capacity(), gc_epoch_);
  recorder_.begin();
  recorder_.mark("upload");
  depth_.record_upload(recorder_, depth_.size());
  pixel_samples_.record_upload(recorder_, pixel_samples_.size());
  if (semantics_) semantics_->record_upload(recorder_);
  record_allocation(recorder_, params);
  recorder_.mark("assign");
  volume_.record_plan_and_assign(recorder_);
  // The listed semantic update keeps pixel indices in 24 bits
  // (shaders/common/semantic_work.glsl); larger frames fuse in place.
  const bool listed_semantics = semantics_ && uint64_t(frame.width) * frame.height < kMaxListedPixels;
  if (listed_semantics) {
    record_semantic_integration(recorder_);
  } else {
    record_integration(recorder_, volume_.touched_entries(), 0, 0, true);
  }
  if (collect) record_collection(recorder_);
  volume_.record_counters_readback(recorder_);
  if (listed_semantics) semantics_->record_work_readback(recorder_);
  recorder_.submit_and_wait();
  vk::add_stage_times(stats.gpu_stages, recorder_.stage_times());
  if (listed_semantics) stats.semantic_quads = semantics_->work_header().item_count;

  const MapCounters c = volume_.last_counters();
  if (c.ray_overflows != 0) {
    throw std::logic_error("allocation: " + std::to_string(c.ray_overflows) +
                           " rays crossed more blocks than one walk takes");
  }
  stats.out_of_range_blocks = c.out_of_range;
  stats.touched_blocks = c.touched_count;
  stats.new_blocks = c.new_count;
  stats.freed_blocks = c.freed_count;
  volume_.note_inserted(c.new_count);
  if (collect) volume_.note_freed(c.freed_count);
  free_blocks_ = c.free_count;
  // Collection ran before any repair: repaired blocks become candidates of
  // the next epoch, which is when they would have been checked anyway.
  if (c.probe_overflows != 0 || c.assigned_count < c.new_count) repair(frame, c, stats);
  max_touched_ = std::max(max_touched_, stats.touched_blocks);
  max_new_ = std::max(max_new_, stats.new_blocks);
  stats.host_ms = clock.elapsed_ms();
  return stats;
}

void TsdfIntegrator::repair(const FusionFrame& frame, MapCounters c, FrameIntegrationStats& stats) {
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
    recorder_.dispatch(allocate_,
                       {volume_.hash_table().whole(), volume_.counters().whole(), frame_params_.whole(),
                        depth_.device().whole(), volume_.pending_entries().whole(),
                        volume_.touched_entries().whole()},
                       nullptr, 0, vk::grid_for(context_, allocation_invocations(), 64));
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
  build_voxel_pipelines();
  recorder_.begin();
  recorder_.mark("assign");
  volume_.record_assign_pending(recorder_, first, count, free_blocks_);
  record_integration(recorder_, volume_.pending_entries(), first, count, false);
  volume_.record_counters_readback(recorder_);
  recorder_.submit_and_wait();
  vk::add_stage_times(stats.gpu_stages, recorder_.stage_times());
  ++stats.repairs;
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
