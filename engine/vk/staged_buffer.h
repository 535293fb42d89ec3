#pragma once
// A device buffer the host rewrites often (per-frame images). Where the
// device memory is host-visible (lavapipe, integrated GPUs, resizable BAR)
// the host writes it in place; elsewhere it writes a staging twin and the
// recorded copy moves the bytes. Callers write only while the device is not
// reading the buffer (semfuse waits for each frame's work).

#include <vulkan/vulkan.h>

#include <string>

#include "engine/vk/buffer.h"

namespace semfuse::engine::vk {

class CommandRecorder;
class Context;

class StagedBuffer {
 public:
  StagedBuffer() = default;
  StagedBuffer(Context& context, VkDeviceSize size, std::string name);

  // Host memory to write the next contents into.
  void* host_data() const { return staging_.valid() ? staging_.mapped() : device_.mapped(); }
  // Records the copy to the device buffer when there is a staging twin, and
  // a barrier that makes the new contents visible to later passes.
  void record_upload(CommandRecorder& rec, VkDeviceSize bytes) const;

  const Buffer& device() const { return device_; }
  VkDeviceSize size() const { return device_.size(); }

 private:
  Buffer device_;
  Buffer staging_;
};

}  // namespace semfuse::engine::vk
