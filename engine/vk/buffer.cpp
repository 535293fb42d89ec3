#include "engine/vk/buffer.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include "engine/vk/context.h"
#include "engine/vk/error.h"

namespace semfuse::engine::vk {
namespace {

// On a CPU device (lavapipe) device memory is host memory, touched first by
// the shaders: with 4 KiB pages every first touch of a large buffer is a
// page fault (12-14 us each on the virtual machines measured, as much as
// the CRF's arithmetic). Asking for transparent huge pages on the 2 MiB
// pages inside the mapping makes that one fault per 2 MiB. A hint only: the
// kernel may decline, and where THP is off nothing changes. (Where THP's
// defrag is "madvise", a fault may first compact memory to find a huge
// page; with memory to spare, as on the machines measured, it does not.)
void prefer_huge_pages(void* mapped, VkDeviceSize bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(mapped) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(mapped) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)mapped;
  (void)bytes;
#endif
}

std::string mib(VkDeviceSize bytes) {
  return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB";
}

}  // namespace

Buffer::Buffer(Context& context, VkDeviceSize size, MemoryUse use, std::string name)
    : context_(&context), size_(size), name_(std::move(name)) {
  if (size == 0) throw std::invalid_argument("buffer '" + name_ + "' has size 0");
  const DeviceLimits& limits = context.limits();
  if (size > limits.max_buffer_size) {
    throw std::runtime_error("buffer '" + name_ + "' needs " + mib(size) +
                             ", over the device's largest allocation (" +
                             mib(limits.max_buffer_size) + "); it must be paged");
  }
  VkDevice device = context.device();

  VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bci.size = size;
  bci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT |
              VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
              VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
              VK_BUFFER_USAGE_VERTEX_BUFFER_BIT |
              VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
  bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  SEMFUSE_VK_CHECK(vkCreateBuffer(device, &bci, nullptr, &buffer_));

  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device, buffer_, &req);
  VkMemoryPropertyFlags required = 0;
  VkMemoryPropertyFlags preferred = 0;
  switch (use) {
    case MemoryUse::Device:
      preferred = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
      break;
    case MemoryUse::Upload:
      required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
      preferred = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
      break;
    case MemoryUse::Readback:
      required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
      preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
      break;
  }
  try {
    context.check_allocation(req.size, "buffer '" + name_ + "'");
  } catch (...) {
    vkDestroyBuffer(device, buffer_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    throw;
  }
  const uint32_t type = context.memory_type(req.memoryTypeBits, required, preferred);
  const VkMemoryPropertyFlags flags = context.memory_type_flags(type);

  VkMemoryDedicatedAllocateInfo dai{VK_STRUCTURE_TYPE_MEMORY_DEDICATED_ALLOCATE_INFO};
  dai.buffer = buffer_;
  // Every buffer may be reached through its address (the block pools are).
  VkMemoryAllocateFlagsInfo afi{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
  afi.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
  dai.pNext = &afi;
  VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  mai.pNext = &dai;
  mai.allocationSize = req.size;
  mai.memoryTypeIndex = type;
  VkResult r = vkAllocateMemory(device, &mai, nullptr, &memory_);
  if (r != VK_SUCCESS) {
    vkDestroyBuffer(device, buffer_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    throw VulkanError("could not allocate " + mib(req.size) + " of device memory for '" + name_ +
                          "' (" + result_name(r) + "); " + mib(context.allocated_bytes()) +
                          " already in use",
                      r);
  }
  allocation_size_ = req.size;
  context.note_allocation(allocation_size_);
  SEMFUSE_VK_CHECK(vkBindBufferMemory(device, buffer_, memory_, 0));

  const bool map = (flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) && (use != MemoryUse::Device || context.maps_device_memory());
  if (map) {
    SEMFUSE_VK_CHECK(vkMapMemory(device, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
    coherent_ = (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT) != 0;
    if (context.is_cpu_device()) prefer_huge_pages(mapped_, allocation_size_);
  }
}

VkDeviceSize max_binding_bytes(const Context& context, VkDeviceSize cap) {
  const VkDeviceSize range = context.limits().max_storage_buffer_range;
  return cap ? std::min(cap, range) : range;
}

Buffer::~Buffer() { release(); }

Buffer::Buffer(Buffer&& other) noexcept { *this = std::move(other); }

Buffer& Buffer::operator=(Buffer&& other) noexcept {
  if (this != &other) {
    release();
    context_ = std::exchange(other.context_, nullptr);
    buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(other.memory_, VK_NULL_HANDLE);
    size_ = std::exchange(other.size_, 0);
    allocation_size_ = std::exchange(other.allocation_size_, 0);
    mapped_ = std::exchange(other.mapped_, nullptr);
    coherent_ = other.coherent_;
    name_ = std::move(other.name_);
  }
  return *this;
}

void Buffer::release() {
  if (!context_) return;
  VkDevice device = context_->device();
  if (buffer_ != VK_NULL_HANDLE) vkDestroyBuffer(device, buffer_, nullptr);
  if (memory_ != VK_NULL_HANDLE) {
    vkFreeMemory(device, memory_, nullptr);
    context_->note_free(allocation_size_);
  }
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  mapped_ = nullptr;
  context_ = nullptr;
}

void Buffer::flush() const {
  if (!mapped_ || coherent_) return;
  VkMappedMemoryRange r{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
  r.memory = memory_;
  r.size = VK_WHOLE_SIZE;
  SEMFUSE_VK_CHECK(vkFlushMappedMemoryRanges(context_->device(), 1, &r));
}

void Buffer::invalidate() const {
  if (!mapped_ || coherent_) return;
  VkMappedMemoryRange r{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
  r.memory = memory_;
  r.size = VK_WHOLE_SIZE;
  SEMFUSE_VK_CHECK(vkInvalidateMappedMemoryRanges(context_->device(), 1, &r));
}

BufferRange Buffer::whole() const { return range(0, size_); }

VkDeviceAddress Buffer::device_address() const {
  VkBufferDeviceAddressInfo info{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO};
  info.buffer = buffer_;
  return vkGetBufferDeviceAddress(context_->device(), &info);
}

BufferRange Buffer::range(VkDeviceSize offset, VkDeviceSize size) const {
  if (offset + size > size_) {
    throw std::out_of_range("binding past the end of buffer '" + name_ + "'");
  }
  if (size > context_->limits().max_storage_buffer_range) {
    throw std::runtime_error("binding of buffer '" + name_ + "' spans " + mib(size) +
                             ", over maxStorageBufferRange (" +
                             mib(context_->limits().max_storage_buffer_range) + ")");
  }
  return BufferRange{buffer_, offset, size};
}

TexelView::TexelView(Context& context, const Buffer& buffer, VkFormat format, uint32_t texel_bytes)
    : context_(&context), buffer_(buffer.handle()), size_(buffer.size()) {
  const uint64_t texels = buffer.size() / texel_bytes;
  if (texels > context.limits().max_texel_buffer_elements) {
    throw std::runtime_error("buffer '" + buffer.name() + "' holds " + std::to_string(texels) +
                             " texels, over the device's limit of " +
                             std::to_string(context.limits().max_texel_buffer_elements) + " for one texel view");
  }
  VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  info.buffer = buffer_;
  info.format = format;
  info.offset = 0;
  info.range = texels * texel_bytes;
  SEMFUSE_VK_CHECK(vkCreateBufferView(context.device(), &info, nullptr, &view_));
}

TexelView::~TexelView() { release(); }

TexelView::TexelView(TexelView&& other) noexcept { *this = std::move(other); }

TexelView& TexelView::operator=(TexelView&& other) noexcept {
  if (this != &other) {
    release();
    context_ = std::exchange(other.context_, nullptr);
    buffer_ = std::exchange(other.buffer_, VK_NULL_HANDLE);
    size_ = std::exchange(other.size_, 0);
    view_ = std::exchange(other.view_, VK_NULL_HANDLE);
  }
  return *this;
}

void TexelView::release() {
  if (view_ != VK_NULL_HANDLE) vkDestroyBufferView(context_->device(), view_, nullptr);
  view_ = VK_NULL_HANDLE;
}

}  // namespace semfuse::engine::vk
