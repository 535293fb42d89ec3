#include "engine/vk/commands.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "engine/vk/context.h"
#include "engine/vk/error.h"
#include "engine/vk/pipeline.h"

namespace semfuse::engine::vk {

void add_stage_times(std::vector<StageTime>& into, const std::vector<StageTime>& from) {
  for (const auto& s : from) {
    auto it = std::find_if(into.begin(), into.end(), [&](const StageTime& t) { return t.stage == s.stage; });
    if (it == into.end()) {
      into.push_back(s);
    } else {
      it->milliseconds += s.milliseconds;
    }
  }
}

Grid grid_for(const Context& context, uint64_t items, uint32_t items_per_group) {
  const uint64_t groups = std::max<uint64_t>(1, (items + items_per_group - 1) / items_per_group);
  const uint64_t max_x = context.limits().max_workgroup_count[0];
  const uint64_t max_y = context.limits().max_workgroup_count[1];
  Grid grid;
  grid.x = static_cast<uint32_t>(std::min(groups, max_x));
  const uint64_t y = (groups + grid.x - 1) / grid.x;
  if (y > max_y) throw std::runtime_error("workload of " + std::to_string(items) + " items is too large to dispatch");
  grid.y = static_cast<uint32_t>(y);
  return grid;
}

CommandRecorder::CommandRecorder(Context& context, uint32_t max_timestamps)
    : context_(context), max_timestamps_(max_timestamps) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = context.command_pool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  SEMFUSE_VK_CHECK(vkAllocateCommandBuffers(context.device(), &ai, &cmd_));
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  SEMFUSE_VK_CHECK(vkCreateFence(context.device(), &fci, nullptr, &fence_));
  if (context.limits().timestamps_supported && max_timestamps_ > 0) {
    VkQueryPoolCreateInfo qci{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qci.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qci.queryCount = max_timestamps_ + 1;
    SEMFUSE_VK_CHECK(vkCreateQueryPool(context.device(), &qci, nullptr, &queries_));
  }
}

CommandRecorder::~CommandRecorder() {
  VkDevice device = context_.device();
  if (queries_) vkDestroyQueryPool(device, queries_, nullptr);
  if (fence_) vkDestroyFence(device, fence_, nullptr);
  if (cmd_) vkFreeCommandBuffers(device, context_.command_pool(), 1, &cmd_);
}

void CommandRecorder::begin() {
  if (recording_) throw std::logic_error("CommandRecorder::begin while recording");
  SEMFUSE_VK_CHECK(vkResetCommandBuffer(cmd_, 0));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  SEMFUSE_VK_CHECK(vkBeginCommandBuffer(cmd_, &bi));
  if (queries_ && timing_) vkCmdResetQueryPool(cmd_, queries_, 0, max_timestamps_ + 1);
  marks_.clear();
  recording_ = true;
}

void CommandRecorder::bind(const ComputePipeline& pipeline, const PassResources& resources, const void* push,
                           uint32_t push_bytes) {
  if (!recording_) throw std::logic_error("dispatch outside begin/submit");
  if (push_bytes != pipeline.push_constant_bytes()) {
    throw std::logic_error("pass '" + pipeline.name() + "' takes " + std::to_string(pipeline.push_constant_bytes()) +
                           " bytes of push constants, got " + std::to_string(push_bytes));
  }
  const std::vector<BufferRange> buffers = gather_bindings(pipeline.declaration(), resources);
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.handle());
  if (!buffers.empty()) {
    std::vector<VkDescriptorBufferInfo> infos;
    std::vector<VkBufferView> views;
    std::vector<VkWriteDescriptorSet> writes;
    infos.reserve(buffers.size());
    views.reserve(buffers.size());
    for (const BufferRange& b : buffers) {
      infos.push_back({b.buffer, b.offset, b.size});
      views.push_back(b.view);
    }
    size_t first = 0;
    for (uint32_t binding = 0; binding < pipeline.bindings().size(); ++binding) {
      const PassBinding& d = pipeline.bindings()[binding];
      VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
      w.dstBinding = binding;
      w.descriptorCount = d.count;
      w.descriptorType = descriptor_type(d.kind);
      if (d.kind == BindingKind::UniformTexel) {
        w.pTexelBufferView = &views[first];
      } else {
        w.pBufferInfo = &infos[first];
      }
      writes.push_back(w);
      first += d.count;
    }
    context_.cmd_push_descriptor_set(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.layout(), 0,
                                     static_cast<uint32_t>(writes.size()), writes.data());
  }
  if (push_bytes > 0) {
    vkCmdPushConstants(cmd_, pipeline.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
  }
}

void CommandRecorder::dispatch(const ComputePipeline& pipeline, const PassResources& resources, const void* push,
                               uint32_t push_bytes, Grid grid) {
  bind(pipeline, resources, push, push_bytes);
  vkCmdDispatch(cmd_, grid.x, grid.y, grid.z);
}

void CommandRecorder::dispatch_indirect(const ComputePipeline& pipeline, const PassResources& resources,
                                        const void* push, uint32_t push_bytes, const Buffer& args,
                                        VkDeviceSize args_offset) {
  bind(pipeline, resources, push, push_bytes);
  vkCmdDispatchIndirect(cmd_, args.handle(), args_offset);
}

void CommandRecorder::barrier() {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                     VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT |
                     VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT |
                           VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT,
                       0, 1, &mb, 0, nullptr, 0, nullptr);
}

void CommandRecorder::host_barrier() {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

void CommandRecorder::memory_barrier(VkPipelineStageFlags src_stages, VkAccessFlags src_access,
                                     VkPipelineStageFlags dst_stages, VkAccessFlags dst_access) {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = src_access;
  mb.dstAccessMask = dst_access;
  vkCmdPipelineBarrier(cmd_, src_stages, dst_stages, 0, 1, &mb, 0, nullptr, 0, nullptr);
}

void CommandRecorder::copy(const Buffer& src, VkDeviceSize src_offset, const Buffer& dst,
                           VkDeviceSize dst_offset, VkDeviceSize bytes) {
  if (bytes == 0) return;
  VkBufferCopy region{src_offset, dst_offset, bytes};
  vkCmdCopyBuffer(cmd_, src.handle(), dst.handle(), 1, &region);
}

void CommandRecorder::fill(const Buffer& dst, uint32_t value, VkDeviceSize offset, VkDeviceSize bytes) {
  vkCmdFillBuffer(cmd_, dst.handle(), offset, bytes, value);
}

void CommandRecorder::update(const Buffer& dst, const void* data, VkDeviceSize bytes, VkDeviceSize offset) {
  if (bytes == 0) return;
  if (bytes > 65536 || bytes % 4 != 0) throw std::logic_error("vkCmdUpdateBuffer takes up to 64 KiB in whole words");
  vkCmdUpdateBuffer(cmd_, dst.handle(), offset, bytes, data);
}

void CommandRecorder::set_timing(bool on) {
  if (recording_) throw std::logic_error("CommandRecorder::set_timing while recording");
  timing_ = on;
}

void CommandRecorder::mark(const std::string& stage) {
  if (!queries_ || !timing_) return;
  if (marks_.size() >= max_timestamps_) throw std::logic_error("too many timestamp marks in one submission");
  vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_,
                      static_cast<uint32_t>(marks_.size()));
  marks_.push_back(stage);
}

void CommandRecorder::submit_and_wait() {
  if (!recording_) throw std::logic_error("submit without begin");
  if (queries_ && !marks_.empty()) {
    vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_,
                        static_cast<uint32_t>(marks_.size()));
  }
  SEMFUSE_VK_CHECK(vkEndCommandBuffer(cmd_));
  recording_ = false;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  SEMFUSE_VK_CHECK(vkResetFences(context_.device(), 1, &fence_));
  SEMFUSE_VK_CHECK(vkQueueSubmit(context_.queue(), 1, &si, fence_));
  SEMFUSE_VK_CHECK(vkWaitForFences(context_.device(), 1, &fence_, VK_TRUE, UINT64_MAX));

  stage_times_.clear();
  if (queries_ && !marks_.empty()) {
    std::vector<uint64_t> ticks(marks_.size() + 1);
    SEMFUSE_VK_CHECK(vkGetQueryPoolResults(context_.device(), queries_, 0,
                                           static_cast<uint32_t>(ticks.size()),
                                           ticks.size() * sizeof(uint64_t), ticks.data(),
                                           sizeof(uint64_t),
                                           VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const double ns_per_tick = context_.limits().timestamp_period_ns;
    for (size_t i = 0; i < marks_.size(); ++i) {
      const double ms = static_cast<double>(ticks[i + 1] - ticks[i]) * ns_per_tick * 1e-6;
      auto it = std::find_if(stage_times_.begin(), stage_times_.end(),
                             [&](const StageTime& s) { return s.stage == marks_[i]; });
      if (it == stage_times_.end()) {
        stage_times_.push_back({marks_[i], ms});
      } else {
        it->milliseconds += ms;
      }
    }
  }
}

void upload(Context& context, const Buffer& dst, const void* data, VkDeviceSize bytes,
            VkDeviceSize dst_offset) {
  if (bytes == 0) return;
  if (dst.mapped()) {
    std::memcpy(static_cast<char*>(dst.mapped()) + dst_offset, data, bytes);
    dst.flush();
    return;
  }
  Buffer staging(context, bytes, MemoryUse::Upload, "staging upload");
  std::memcpy(staging.mapped(), data, bytes);
  staging.flush();
  CommandRecorder rec(context, 0);
  rec.begin();
  rec.copy(staging, 0, dst, dst_offset, bytes);
  rec.submit_and_wait();
}

void download(Context& context, const Buffer& src, void* data, VkDeviceSize bytes,
              VkDeviceSize src_offset) {
  if (bytes == 0) return;
  if (src.mapped()) {
    src.invalidate();
    std::memcpy(data, static_cast<const char*>(src.mapped()) + src_offset, bytes);
    return;
  }
  Buffer staging(context, bytes, MemoryUse::Readback, "staging download");
  CommandRecorder rec(context, 0);
  rec.begin();
  rec.copy(src, src_offset, staging, 0, bytes);
  rec.host_barrier();
  rec.submit_and_wait();
  staging.invalidate();
  std::memcpy(data, staging.mapped(), bytes);
}

}  // namespace semfuse::engine::vk
