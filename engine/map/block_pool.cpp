#include "engine/map/block_pool.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "engine/util/stopwatch.h"
#include "engine/vk/commands.h"
#include "engine/vk/context.h"

namespace semfuse::engine {

BlockPool::BlockPool(vk::Context& context, std::string name, uint32_t block_bytes, uint32_t blocks_per_page,
                     uint64_t max_bound_bytes)
    : context_(&context),
      name_(std::move(name)),
      block_bytes_(block_bytes),
      max_bound_bytes_(vk::max_binding_bytes(context, max_bound_bytes)) {
  if (block_bytes == 0 || block_bytes % 16 != 0) {
    throw std::invalid_argument("block pool '" + name_ + "': a block of " + std::to_string(block_bytes) +
                                " bytes is not a whole number of 16-byte quads");
  }
  const uint64_t page_bytes = std::min({uint64_t(context.limits().max_texel_buffer_elements) * 16,
                                        context.limits().max_memory_allocation_size,
                                        context.limits().max_buffer_size, kMaxPageBytes});
  blocks_per_page_ = static_cast<uint32_t>(page_bytes / block_bytes);
  if (blocks_per_page > 0) blocks_per_page_ = std::min(blocks_per_page_, blocks_per_page);
  if (blocks_per_page_ == 0) {
    throw std::runtime_error("block pool '" + name_ + "': one block's " + std::to_string(block_bytes) +
                             " bytes exceed the device's largest allocation");
  }
  // Two 64-bit addresses a uvec4 of the std140 table.
  table_ = vk::Buffer(context, kMaxPages * sizeof(uint64_t), vk::MemoryUse::Device, name_ + " page table");
}

void BlockPool::grow(uint32_t blocks) {
  if (blocks <= capacity_) return;
  const Stopwatch clock;
  const uint32_t before = capacity_;
  first_texels_ = vk::TexelView();  // the view goes before its buffer
  vk::CommandRecorder rec(*context_, 0);
  rec.begin();
  while (capacity_ < blocks) {
    const uint32_t in_last = capacity_ % blocks_per_page_;
    const bool last_is_partial = !pages_.empty() && in_last != 0;
    if (!last_is_partial && pages_.size() == kMaxPages) {
      throw std::runtime_error("block pool '" + name_ + "' is at its limit of " + std::to_string(kMaxPages) +
                               " pages (" + std::to_string(capacity_) + " blocks)");
    }
    const uint32_t page_start = last_is_partial ? capacity_ - in_last : capacity_;
    const uint32_t page_blocks = static_cast<uint32_t>(std::min<uint64_t>(blocks_per_page_, uint64_t(blocks) - page_start));
    vk::Buffer page(*context_, uint64_t(page_blocks) * block_bytes_, vk::MemoryUse::Device,
                    name_ + " page " + std::to_string(page_start / blocks_per_page_));
    rec.fill(page, 0);
    if (last_is_partial) {
      rec.barrier();
      rec.copy(pages_.back(), 0, page, 0, uint64_t(in_last) * block_bytes_);
      // The old page must outlive the copy: submit before replacing it.
      rec.barrier();
      rec.submit_and_wait();
      rec.begin();
      pages_.back() = std::move(page);
    } else {
      pages_.push_back(std::move(page));
    }
    capacity_ = page_start + page_blocks;
  }
  rec.barrier();
  rec.submit_and_wait();
  refresh_views();
  // Growth allocates and first touches memory (2-3 ms a MiB on the VMs
  // measured, docs/benchmarks.md): SEMFUSE_LOG_POOLS=1 prints what it cost.
  if (const char* log = std::getenv("SEMFUSE_LOG_POOLS"); log && *log && *log != '0') {
    std::fprintf(stderr, "semfuse: %s pool %u -> %u blocks (%u pages) in %.1f ms\n", name_.c_str(), before, capacity_,
                 page_count(), clock.elapsed_ms());
  }
}

void BlockPool::refresh_views() {
  std::vector<uint64_t> addresses(kMaxPages, 0);
  for (size_t i = 0; i < pages_.size(); ++i) addresses[i] = pages_[i].device_address();
  vk::upload(*context_, table_, addresses.data(), addresses.size() * sizeof(uint64_t));
  first_texels_ = vk::TexelView(*context_, pages_.front(), VK_FORMAT_R32G32B32A32_UINT, 16);
}

PoolAccess BlockPool::access() const {
  if (pages_.size() > 1) return PoolAccess::Addresses;
  const bool fits_binding = pages_.empty() || pages_.front().size() <= max_bound_bytes_;
  return fits_binding ? PoolAccess::Bound : PoolAccess::TexelsAndAddresses;
}

vk::BufferRange BlockPool::first_page() const {
  const vk::Buffer& page = pages_.front();
  return page.range(0, std::min<uint64_t>(page.size(), context_->limits().max_storage_buffer_range));
}

void BlockPool::bind(vk::PassResources& resources, std::string_view table, std::string_view page,
                     std::string_view texel_view) const {
  if (pages_.empty()) throw std::logic_error("block pool '" + name_ + "' bound before it holds a page");
  resources.set(table, page_table()).set(page, first_page()).set(texel_view, first_page_texels());
}

void BlockPool::read(uint32_t slot, uint32_t offset, void* out, uint32_t bytes) const {
  if (slot >= capacity_ || uint64_t(offset) + bytes > block_bytes_) {
    throw std::out_of_range("block pool '" + name_ + "': read outside block " + std::to_string(slot));
  }
  vk::download(*context_, page_of(slot), out, bytes, offset_of(slot) + offset);
}

void BlockPool::write(uint32_t slot, uint32_t offset, const void* in, uint32_t bytes) {
  if (slot >= capacity_ || uint64_t(offset) + bytes > block_bytes_) {
    throw std::out_of_range("block pool '" + name_ + "': write outside block " + std::to_string(slot));
  }
  vk::upload(*context_, page_of(slot), in, bytes, offset_of(slot) + offset);
}

}  // namespace semfuse::engine
