#pragma once
// Device buffers. Every buffer is usable as a storage or uniform buffer, a
// copy source and target, an indirect-argument, vertex and index buffer,
// has a device address, and owns one dedicated allocation. A buffer never
// exceeds the device's maxMemoryAllocationSize; a binding of it never
// exceeds maxStorageBufferRange (128 MiB on lavapipe). State larger than one
// allocation lives in pages reached through their device addresses
// (engine/map/block_pool.h).

#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>

namespace semfuse::engine::vk {

class Context;

enum class MemoryUse {
  // GPU-side storage. Host-visible too where the device has such memory
  // (lavapipe, integrated GPUs, resizable BAR), which lets uploads skip the
  // staging copy.
  Device,
  // Host-written, device-read staging memory.
  Upload,
  // Device-written, host-read memory.
  Readback,
};

// A bindable window of a buffer.
struct BufferRange {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceSize offset = 0;
  VkDeviceSize size = 0;
  VkBufferView view = VK_NULL_HANDLE;  // texel-buffer bindings only: the view to bind
};

// The most bytes one storage-buffer binding may span on `context`'s
// device (maxStorageBufferRange), or `cap` where that is smaller and not 0:
// tests shrink the bindings of paged and windowed arrays to run their
// paging on small inputs.
VkDeviceSize max_binding_bytes(const Context& context, VkDeviceSize cap = 0);

class Buffer {
 public:
  Buffer() = default;
  Buffer(Context& context, VkDeviceSize size, MemoryUse use, std::string name);
  ~Buffer();
  Buffer(Buffer&& other) noexcept;
  Buffer& operator=(Buffer&& other) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  bool valid() const { return buffer_ != VK_NULL_HANDLE; }
  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  const std::string& name() const { return name_; }

  // Host pointer to the contents, or nullptr where the memory is not
  // host-visible. Call invalidate() before reading what the device wrote and
  // flush() after writing, both no-ops on coherent memory.
  void* mapped() const { return mapped_; }
  template <typename T>
  T* data() const {
    return static_cast<T*>(mapped_);
  }
  void flush() const;
  void invalidate() const;

  // The whole buffer, or a window of it, as a storage-buffer binding; throws
  // when the window exceeds maxStorageBufferRange.
  BufferRange whole() const;
  BufferRange range(VkDeviceSize offset, VkDeviceSize size) const;
  // Where shaders reach the buffer through GL_EXT_buffer_reference: no
  // binding, so no maxStorageBufferRange, only the allocation limit.
  VkDeviceAddress device_address() const;

 private:
  void release();

  Context* context_ = nullptr;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  VkDeviceSize allocation_size_ = 0;
  void* mapped_ = nullptr;
  bool coherent_ = true;
  std::string name_;
};

// A buffer seen as an array of texels of one format, for texel-buffer
// bindings: lavapipe fetches texels a good deal faster than it gathers from
// a storage buffer (docs/lavapipe.md). The buffer must outlive the view.
class TexelView {
 public:
  TexelView() = default;
  // Throws when the buffer holds more texels than one view may address
  // (maxTexelBufferElements, at least 65,536; 2^27 on lavapipe).
  TexelView(Context& context, const Buffer& buffer, VkFormat format, uint32_t texel_bytes);
  ~TexelView();
  TexelView(TexelView&& other) noexcept;
  TexelView& operator=(TexelView&& other) noexcept;
  TexelView(const TexelView&) = delete;
  TexelView& operator=(const TexelView&) = delete;

  // The whole buffer as a texel-buffer binding.
  BufferRange binding() const { return {buffer_, 0, size_, view_}; }

 private:
  void release();

  Context* context_ = nullptr;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  VkBufferView view_ = VK_NULL_HANDLE;
};

}  // namespace semfuse::engine::vk
