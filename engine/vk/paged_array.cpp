#include "engine/vk/paged_array.h"

#include <algorithm>
#include <stdexcept>

#include "engine/vk/commands.h"
#include "engine/vk/context.h"

namespace semfuse::engine::vk {

PagedArray::PagedArray(Context& context, std::string name, uint32_t record_bytes,
                       uint32_t records_per_page, uint32_t max_pages)
    : context_(&context), name_(std::move(name)), record_bytes_(record_bytes), max_pages_(max_pages) {
  if (record_bytes == 0 || record_bytes % 4 != 0) {
    throw std::invalid_argument("paged array '" + name_ + "': record size must be a positive multiple of 4");
  }
  const VkDeviceSize limit = std::min(context.limits().max_buffer_size,
                                      context.limits().max_storage_buffer_range);
  const uint64_t fit = limit / record_bytes;
  if (fit == 0) throw std::invalid_argument("paged array '" + name_ + "': one record exceeds a page");
  records_per_page_ = static_cast<uint32_t>(std::min<uint64_t>(records_per_page, fit));
  table_ = Buffer(context, sizeof(uint64_t) * std::max(1u, max_pages_), MemoryUse::Device, name_ + " page table");
  std::vector<uint64_t> zeros(std::max(1u, max_pages_), 0);
  upload(context, table_, zeros.data(), zeros.size() * sizeof(uint64_t));
}

void PagedArray::add_page() {
  if (pages_.size() >= max_pages_) {
    throw std::runtime_error("paged array '" + name_ + "' is at its limit of " +
                             std::to_string(max_pages_) + " pages");
  }
  pages_.emplace_back(*context_, page_bytes(), MemoryUse::Device,
                      name_ + " page " + std::to_string(pages_.size()));
  const uint64_t address = pages_.back().device_address();
  upload(*context_, table_, &address, sizeof(address), (pages_.size() - 1) * sizeof(uint64_t));
}

void PagedArray::reserve(uint64_t records) {
  while (capacity() < records) add_page();
}

void PagedArray::write(uint64_t first_record, const void* data, uint64_t record_count) {
  const char* src = static_cast<const char*>(data);
  uint64_t r = first_record;
  const uint64_t end = first_record + record_count;
  if (end > capacity()) throw std::out_of_range("write past the end of paged array '" + name_ + "'");
  while (r < end) {
    const uint32_t p = static_cast<uint32_t>(r / records_per_page_);
    const uint64_t in_page = r % records_per_page_;
    const uint64_t n = std::min<uint64_t>(end - r, records_per_page_ - in_page);
    upload(*context_, pages_[p], src, n * record_bytes_, in_page * record_bytes_);
    src += n * record_bytes_;
    r += n;
  }
}

void PagedArray::read(uint64_t first_record, void* data, uint64_t record_count) const {
  char* dst = static_cast<char*>(data);
  uint64_t r = first_record;
  const uint64_t end = first_record + record_count;
  if (end > capacity()) throw std::out_of_range("read past the end of paged array '" + name_ + "'");
  while (r < end) {
    const uint32_t p = static_cast<uint32_t>(r / records_per_page_);
    const uint64_t in_page = r % records_per_page_;
    const uint64_t n = std::min<uint64_t>(end - r, records_per_page_ - in_page);
    download(*context_, pages_[p], dst, n * record_bytes_, in_page * record_bytes_);
    dst += n * record_bytes_;
    r += n;
  }
}

}  // namespace semfuse::engine::vk
