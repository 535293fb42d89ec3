#pragma once
// An array of fixed-size records spread over pages, each page its own buffer
// and allocation, so the array can outgrow maxMemoryAllocationSize and
// maxStorageBufferRange and can grow without copying. Shaders reach a record
// through a page table of buffer device addresses (shaders/common/paged.glsl);
// lavapipe has no non-uniform descriptor indexing, pointers need none.

#include <cstdint>
#include <string>
#include <vector>

#include "engine/vk/buffer.h"

namespace semfuse::engine::vk {

class Context;

class PagedArray {
 public:
  PagedArray() = default;
  // `record_bytes`: size of one record (a multiple of 4). `records_per_page`
  // is lowered, if needed, so one page fits the device's allocation and
  // binding limits. `max_pages` bounds the page table.
  PagedArray(Context& context, std::string name, uint32_t record_bytes, uint32_t records_per_page,
             uint32_t max_pages);

  // Adds pages until at least `records` fit; throws past max_pages.
  void reserve(uint64_t records);
  void add_page();

  uint64_t capacity() const { return static_cast<uint64_t>(pages_.size()) * records_per_page_; }
  uint32_t records_per_page() const { return records_per_page_; }
  uint32_t record_bytes() const { return record_bytes_; }
  uint32_t page_count() const { return static_cast<uint32_t>(pages_.size()); }
  uint32_t max_pages() const { return max_pages_; }
  VkDeviceSize page_bytes() const { return static_cast<VkDeviceSize>(record_bytes_) * records_per_page_; }
  VkDeviceSize bytes() const { return page_bytes() * pages_.size(); }
  const Buffer& page(uint32_t i) const { return pages_[i]; }

  // uint64 device address per page, bound by shaders as `PageTable`.
  const Buffer& page_table() const { return table_; }

  // Host access for setup and tests (goes through staging where needed).
  void write(uint64_t first_record, const void* data, uint64_t record_count);
  void read(uint64_t first_record, void* data, uint64_t record_count) const;

 private:
  Context* context_ = nullptr;
  std::string name_;
  uint32_t record_bytes_ = 0;
  uint32_t records_per_page_ = 0;
  uint32_t max_pages_ = 0;
  std::vector<Buffer> pages_;
  Buffer table_;
};

}  // namespace semfuse::engine::vk
