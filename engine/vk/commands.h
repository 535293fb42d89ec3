#pragma once
// Command recording for compute work: dispatches with pushed descriptors and
// push constants, the barriers between dependent passes, copies, and GPU
// timestamps that attribute device time to named stages. Graphics users
// (engine/render) record their render pass through handle() between begin()
// and submit_and_wait(). One recorder owns
// one command buffer and one fence; record, submit, wait, read the times.

#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/vk/buffer.h"
#include "engine/vk/pass.h"

namespace semfuse::engine::vk {

class Context;
class ComputePipeline;

// A 1-D workload split into a 2-D grid of workgroups, since a dimension holds
// at most 65,535 groups on lavapipe. Shaders rebuild the flat group index as
// gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x and bounds-check.
struct Grid {
  uint32_t x = 1, y = 1, z = 1;
};
Grid grid_for(const Context& context, uint64_t items, uint32_t items_per_group);

struct StageTime {
  std::string stage;
  double milliseconds = 0.0;
};

// Adds `from` into `into`, summing stages both name.
void add_stage_times(std::vector<StageTime>& into, const std::vector<StageTime>& from);

class CommandRecorder {
 public:
  explicit CommandRecorder(Context& context, uint32_t max_timestamps = 64);
  ~CommandRecorder();
  CommandRecorder(const CommandRecorder&) = delete;
  CommandRecorder& operator=(const CommandRecorder&) = delete;

  Context& context() const { return context_; }

  void begin();

  // Dispatches `pipeline` with the buffers its declaration names, taken
  // from `resources` (engine/vk/pass.h), and its push constants.
  void dispatch(const ComputePipeline& pipeline, const PassResources& resources, const void* push,
                uint32_t push_bytes, Grid grid);
  template <typename Push>
  void dispatch(const ComputePipeline& pipeline, const PassResources& resources, const Push& push, Grid grid) {
    dispatch(pipeline, resources, &push, sizeof(Push), grid);
  }
  // A pass without push constants.
  void dispatch(const ComputePipeline& pipeline, const PassResources& resources, Grid grid) {
    dispatch(pipeline, resources, nullptr, 0, grid);
  }
  // The same, with the workgroup counts read from `args` at `args_offset`.
  void dispatch_indirect(const ComputePipeline& pipeline, const PassResources& resources, const void* push,
                         uint32_t push_bytes, const Buffer& args, VkDeviceSize args_offset);
  template <typename Push>
  void dispatch_indirect(const ComputePipeline& pipeline, const PassResources& resources, const Push& push,
                         const Buffer& args, VkDeviceSize args_offset = 0) {
    dispatch_indirect(pipeline, resources, &push, sizeof(Push), args, args_offset);
  }
  void dispatch_indirect(const ComputePipeline& pipeline, const PassResources& resources, const Buffer& args,
                         VkDeviceSize args_offset = 0) {
    dispatch_indirect(pipeline, resources, nullptr, 0, args, args_offset);
  }

  // Makes every earlier shader or transfer write visible to every later
  // shader, transfer and indirect-argument read. Semfuse's passes depend on
  // their predecessors through memory, so one full barrier is the honest one.
  void barrier();
  // Makes earlier device writes visible to the host once the fence signals.
  void host_barrier();
  // A barrier between named stages and accesses, for work outside the
  // compute pattern above (the renderer's vertex input and attachments).
  void memory_barrier(VkPipelineStageFlags src_stages, VkAccessFlags src_access, VkPipelineStageFlags dst_stages,
                      VkAccessFlags dst_access);

  void copy(const Buffer& src, VkDeviceSize src_offset, const Buffer& dst, VkDeviceSize dst_offset,
            VkDeviceSize bytes);
  void fill(const Buffer& dst, uint32_t value, VkDeviceSize offset = 0,
            VkDeviceSize bytes = VK_WHOLE_SIZE);
  // Writes up to 64 KiB of host data into `dst` from the command buffer
  // itself (vkCmdUpdateBuffer): per-frame constants need no staging buffer.
  void update(const Buffer& dst, const void* data, VkDeviceSize bytes, VkDeviceSize offset = 0);

  // From here until the next mark (or the end), device time goes to `stage`.
  void mark(const std::string& stage);
  // Whether the recordings from the next begin() write their marks'
  // timestamps (default yes). Timestamps are not free: on lavapipe each one
  // waits for the work before it, about 0.1 ms, so per-frame work samples
  // them on some frames only.
  void set_timing(bool on);

  void submit_and_wait();

  // Device time per marked stage in the last submission, in recording order;
  // stages marked more than once are summed. Empty without timestamps.
  const std::vector<StageTime>& stage_times() const { return stage_times_; }

  VkCommandBuffer handle() const { return cmd_; }

 private:
  void bind(const ComputePipeline& pipeline, const PassResources& resources, const void* push, uint32_t push_bytes);

  Context& context_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  uint32_t max_timestamps_ = 0;
  std::vector<std::string> marks_;
  std::vector<StageTime> stage_times_;
  bool recording_ = false;
  bool timing_ = true;
};

// One-shot helpers for setup and tests: copy host data into a buffer and back,
// through a staging buffer when the memory is not host-visible.
void upload(Context& context, const Buffer& dst, const void* data, VkDeviceSize bytes,
            VkDeviceSize dst_offset = 0);
void download(Context& context, const Buffer& src, void* data, VkDeviceSize bytes,
              VkDeviceSize src_offset = 0);

}  // namespace semfuse::engine::vk
