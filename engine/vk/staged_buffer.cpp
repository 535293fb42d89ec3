#include "engine/vk/staged_buffer.h"

#include "engine/vk/commands.h"
#include "engine/vk/context.h"

namespace semfuse::engine::vk {

StagedBuffer::StagedBuffer(Context& context, VkDeviceSize size, std::string name)
    : device_(context, size, MemoryUse::Device, name) {
  if (!device_.mapped()) staging_ = Buffer(context, size, MemoryUse::Upload, name + " staging");
}

void StagedBuffer::record_upload(CommandRecorder& rec, VkDeviceSize bytes) const {
  if (staging_.valid()) {
    staging_.flush();
    rec.copy(staging_, 0, device_, 0, bytes);
  } else {
    device_.flush();
  }
  rec.barrier();
}

}  // namespace semfuse::engine::vk
