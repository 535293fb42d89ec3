#include "engine/fusion/tsdf_integrator.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

struct WorkPush {
  uint32_t first;
  uint32_t count;
};
struct CollectPush {
  uint32_t slot_count;
  uint32_t table_capacity;
};

vk::ComputePipeline make_pipeline(vk::Context& ctx, const SparseVolume& volume, const char* shader,
                                  uint32_t buffers, uint32_t push_bytes) {
  return vk::ComputePipeline(ctx, {shader, buffers, push_bytes, {{0, volume.blocks_per_page()}}});
}

void append_stages(std::vector<vk::StageTime>& into, const std::vector<vk::StageTime>& from) {
  for (const auto& s : from) {
    auto it = std::find_if(into.begin(), into.end(), [&](const vk::StageTime& t) { return t.stage == s.stage; });
    if (it == into.end()) {
      into.push_back(s);
    } else {
      it->milliseconds += s.milliseconds;
    }
  }
}

bool finite_pose(const Eigen::Matrix4d& m) { return m.allFinite(); }

}  // namespace

TsdfIntegrator::TsdfIntegrator(vk::Context& context, SparseVolume& volume, const TsdfParams& params)
    : context_(context), volume_(volume), params_(params), recorder_(context) {
  params_.validate();
  if (std::abs(volume.voxel_size() - params.voxel_size) > 1e-9f) {
    throw std::invalid_argument("the TSDF parameters and the volume disagree on the voxel size");
  }
  allocate_ = make_pipeline(context, volume, "fusion/allocate_blocks", 6, 0);
  integrate_ = make_pipeline(context, volume, "fusion/integrate_tsdf", 6, sizeof(WorkPush));
  collect_ = make_pipeline(context, volume, "fusion/free_empty_blocks", 5, sizeof(CollectPush));
  frame_params_ = vk::Buffer(context, sizeof(GpuFrameParams), vk::MemoryUse::Device, "frame params");
}

void TsdfIntegrator::prepare_images(const FusionFrame& frame) {
  if (frame.width == 0 || frame.height == 0 || frame.depth == nullptr) {
    throw std::invalid_argument("fusion frame has no depth image");
  }
  const uint64_t pixels = uint64_t(frame.width) * frame.height;
  if (frame.width != image_width_ || frame.height != image_height_) {
    depth_ = vk::StagedBuffer(context_, (pixels + 1) / 2 * sizeof(uint32_t), "depth image");
    color_ = vk::StagedBuffer(context_, pixels * sizeof(uint32_t), "color image");
    image_width_ = frame.width;
    image_height_ = frame.height;
  }
  std::memcpy(depth_.host_data(), frame.depth, pixels * sizeof(uint16_t));
  if (pixels % 2) static_cast<uint16_t*>(depth_.host_data())[pixels] = 0;
  if (frame.rgb) {
    auto* dst = static_cast<uint32_t*>(color_.host_data());
    const uint8_t* src = frame.rgb;
    for (uint64_t i = 0; i < pixels; ++i, src += 3) {
      dst[i] = uint32_t(src[0]) | (uint32_t(src[1]) << 8) | (uint32_t(src[2]) << 16) | 0xFF000000u;
    }
  }
}

void TsdfIntegrator::record_allocation(vk::CommandRecorder& rec, const GpuFrameParams& params,
                                       bool reset_counters) {
  rec.update(frame_params_, &params, sizeof(params));
  if (reset_counters) volume_.record_reset_pass_counters(rec);
  rec.barrier();
  rec.mark("allocate");
  const vk::Grid grid{(image_width_ + 7) / 8, (image_height_ + 7) / 8, 1};
  rec.dispatch(allocate_,
               {volume_.hash_table().whole(), volume_.counters().whole(), frame_params_.whole(),
                depth_.device().whole(), volume_.pending_entries().whole(), volume_.touched_entries().whole()},
               nullptr, 0, grid);
  volume_.record_counters_readback(rec);
}

void TsdfIntegrator::record_collection(vk::CommandRecorder& rec) {
  rec.mark("collect");
  const CollectPush push{volume_.block_capacity(), volume_.hash_capacity()};
  rec.dispatch(collect_,
               {volume_.hash_table().whole(), volume_.voxel_pages().page_table().whole(),
                volume_.counters().whole(), volume_.slot_records().whole(), volume_.free_slots().whole()},
               push, vk::grid_for(context_, volume_.block_capacity(), 1));
  rec.barrier();
}

FrameIntegrationStats TsdfIntegrator::integrate(const FusionFrame& frame) {
  const auto start = std::chrono::steady_clock::now();
  if (!finite_pose(frame.camera_to_world)) {
    throw std::invalid_argument("fusion frame has a pose with inf or NaN entries");
  }
  FrameIntegrationStats stats;
  prepare_images(frame);
  // Make room before the pass so in-pass rehashes stay rare.
  volume_.reserve_table_entries(std::max<uint32_t>(2 * max_touched_, 1024));

  // Submission 1: upload and allocate.
  GpuFrameParams params = make_frame_params(frame, params_, ++pass_id_, volume_.hash_capacity());
  recorder_.begin();
  recorder_.mark("upload");
  depth_.record_upload(recorder_, depth_.size());
  if (frame.rgb) color_.record_upload(recorder_, color_.size());
  record_allocation(recorder_, params, true);
  recorder_.submit_and_wait();
  append_stages(stats.gpu_stages, recorder_.stage_times());
  MapCounters c = volume_.last_counters();
  stats.out_of_range_blocks = c.out_of_range;
  if (c.ray_overflows != 0) {
    throw std::logic_error("allocation: " + std::to_string(c.ray_overflows) +
                           " rays crossed more blocks than one pass walks");
  }
  // An insert that ran out of probes left its block out: grow the table and
  // walk the rays again. Blocks already inserted are found, not duplicated.
  while (c.probe_overflows != 0) {
    if (++stats.rehashes > 8) throw std::runtime_error("the block hash table keeps overflowing");
    volume_.rehash(volume_.hash_capacity() * 2);
    params = make_frame_params(frame, params_, ++pass_id_, volume_.hash_capacity());
    recorder_.begin();
    record_allocation(recorder_, params, false);
    recorder_.submit_and_wait();
    append_stages(stats.gpu_stages, recorder_.stage_times());
    c = volume_.last_counters();
  }
  stats.new_blocks = c.new_count;
  stats.touched_blocks = c.touched_count;
  max_touched_ = std::max(max_touched_, c.touched_count);
  volume_.note_inserted(c.new_count);
  volume_.reserve_free_blocks(c.new_count, c.free_count);

  // Submission 2: slots for the new blocks, integration, collection.
  ++frames_;
  const bool collect = params_.gc_every_frames > 0 && frames_ % params_.gc_every_frames == 0;
  recorder_.begin();
  volume_.record_reset_pass_counters(recorder_);
  recorder_.barrier();
  recorder_.mark("assign");
  volume_.record_assign_pending(recorder_, c.new_count);
  recorder_.mark("integrate");
  if (c.touched_count > 0) {
    const WorkPush push{0, c.touched_count};
    recorder_.dispatch(integrate_,
                       {volume_.hash_table().whole(), volume_.voxel_pages().page_table().whole(),
                        frame_params_.whole(), depth_.device().whole(), color_.device().whole(),
                        volume_.touched_entries().whole()},
                       push, vk::grid_for(context_, c.touched_count, 1));
    recorder_.barrier();
  }
  if (collect) record_collection(recorder_);
  volume_.record_counters_readback(recorder_);
  recorder_.submit_and_wait();
  append_stages(stats.gpu_stages, recorder_.stage_times());
  if (collect) {
    stats.freed_blocks = volume_.last_counters().freed_count;
    volume_.note_freed(stats.freed_blocks);
  }
  stats.host_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

uint32_t TsdfIntegrator::collect_garbage() {
  recorder_.begin();
  volume_.record_reset_pass_counters(recorder_);
  recorder_.barrier();
  record_collection(recorder_);
  volume_.record_counters_readback(recorder_);
  recorder_.submit_and_wait();
  const uint32_t freed = volume_.last_counters().freed_count;
  volume_.note_freed(freed);
  return freed;
}

}  // namespace semfuse::engine
