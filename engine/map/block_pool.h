#pragma once
// Per-block device state indexed by block-pool slot: the voxels
// (SparseVolume) and each voxel layer's state (engine/fusion/voxel_layer.h)
// live in one BlockPool each. A pool is a list of pages of whole blocks,
// each page its own buffer of at most 1 GiB (less where the device's
// allocations are smaller). Shaders reach a block through its page's device
// address, which they read from the pool's page table, a uniform buffer
// (shaders/common/block_pool.glsl): no descriptor per page and no binding
// limit, so a pool holds as many blocks as memory allows (kMaxPages pages).
// The last page grows by reallocation until it is full, then the next one
// starts; fresh memory reads as zero.

#include <cstdint>
#include <string>
#include <vector>

#include "engine/vk/buffer.h"
#include "engine/vk/pipeline.h"

namespace semfuse::engine {

class BlockPool {
 public:
  // Pages the page table holds (MAX_POOL_PAGES in common/block_pool.glsl).
  static constexpr uint32_t kMaxPages = 2048;
  // A page is never larger than this, so pools on devices with huge
  // allocations still grow in steps a run can afford.
  static constexpr uint64_t kMaxPageBytes = 1ull << 30;

  BlockPool() = default;
  // `block_bytes`, a multiple of 16, a block. `blocks_per_page` 0: as many
  // as one page holds; smaller only to test the paging.
  BlockPool(vk::Context& context, std::string name, uint32_t block_bytes, uint32_t blocks_per_page = 0);

  // Grows the pool to at least `blocks` slots (device idle). Throws, naming
  // the pool, past kMaxPages pages.
  void grow(uint32_t blocks);

  uint32_t capacity() const { return capacity_; }
  uint32_t block_bytes() const { return block_bytes_; }
  uint32_t blocks_per_page() const { return blocks_per_page_; }
  uint32_t page_count() const { return static_cast<uint32_t>(pages_.size()); }
  uint64_t device_bytes() const { return uint64_t(capacity_) * block_bytes_; }
  // The page table, for the pool's uniform-buffer binding.
  vk::BufferRange page_table() const { return table_.whole(); }
  // The page that holds `slot` and the byte offset of the slot's block in
  // it, for host reads and writes.
  const vk::Buffer& page_of(uint32_t slot) const { return pages_.at(slot / blocks_per_page_); }
  uint64_t offset_of(uint32_t slot) const { return uint64_t(slot % blocks_per_page_) * block_bytes_; }
  // `bytes` of block `slot` from byte `offset` on, to or from the host
  // (device idle).
  void read(uint32_t slot, uint32_t offset, void* out, uint32_t bytes) const;
  void write(uint32_t slot, uint32_t offset, const void* in, uint32_t bytes);

 private:
  void write_page_table();

  vk::Context* context_ = nullptr;
  std::string name_;
  uint32_t block_bytes_ = 0;
  uint32_t blocks_per_page_ = 0;
  uint32_t capacity_ = 0;
  std::vector<vk::Buffer> pages_;
  vk::Buffer table_;
};

}  // namespace semfuse::engine
