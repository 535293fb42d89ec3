#pragma once
// Per-block device state indexed by block-pool slot: the voxels
// (SparseVolume) and each voxel layer's state (engine/fusion/voxel_layer.h)
// live in one BlockPool each. A pool is a list of pages of whole blocks,
// each page its own buffer of at most 1 GiB (and what one texel view
// spans). The last page grows by reallocation until it is full, then the
// next one starts; fresh memory reads as zero.
//
// Shaders reach a pool in one of three ways (PoolAccess, shaders/common/
// block_pool.glsl), a specialisation constant of their pipelines:
//   - Bound: one page that fits one storage binding (128 MiB on lavapipe):
//     read through the page's texel view, written through its storage
//     binding, lavapipe's fastest accesses;
//   - TexelsAndAddresses: one larger page: read through its texel view,
//     written through its device address;
//   - Addresses: more pages: read and written through each page's device
//     address, read from the pool's page table (a uniform buffer). No
//     descriptor per page and no binding limit, so a pool holds as many
//     blocks as memory allows (kMaxPages pages).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/vk/buffer.h"
#include "engine/vk/pass.h"
#include "engine/vk/pipeline.h"

namespace semfuse::engine {

enum class PoolAccess : uint32_t { Bound = 0, TexelsAndAddresses = 1, Addresses = 2 };

class BlockPool {
 public:
  // Pages the page table holds (MAX_POOL_PAGES in common/block_pool.glsl).
  static constexpr uint32_t kMaxPages = 2048;
  // A page is never larger than this, so pools on devices with huge
  // bindings still grow in steps a run can afford.
  static constexpr uint64_t kMaxPageBytes = 1ull << 30;

  BlockPool() = default;
  // `block_bytes`, a multiple of 16, a block. `blocks_per_page` 0: as many
  // as one page holds; `max_bound_bytes` 0: the device's storage binding
  // limit, the largest page that is Bound. Both smaller only to test the
  // paging and the accesses.
  BlockPool(vk::Context& context, std::string name, uint32_t block_bytes, uint32_t blocks_per_page = 0,
            uint64_t max_bound_bytes = 0);

  // Grows the pool to at least `blocks` slots (device idle). Throws, naming
  // the pool, past kMaxPages pages.
  void grow(uint32_t blocks);

  uint32_t capacity() const { return capacity_; }
  uint32_t block_bytes() const { return block_bytes_; }
  uint32_t blocks_per_page() const { return blocks_per_page_; }
  uint32_t page_count() const { return static_cast<uint32_t>(pages_.size()); }
  // How shaders reach the pool as it is now; users rebuild their pipelines
  // when it changes.
  PoolAccess access() const;
  uint64_t device_bytes() const { return uint64_t(capacity_) * block_bytes_; }
  // The page table, for the pool's uniform-buffer binding.
  vk::BufferRange page_table() const { return table_.whole(); }
  // Page 0 as a storage binding (its first maxStorageBufferRange bytes: all
  // of it when the access is Bound) and as uvec4 texels.
  vk::BufferRange first_page() const;
  vk::BufferRange first_page_texels() const { return first_texels_.binding(); }
  // The pool's three bindings under `table`, `page` and `texel_view`, the
  // names a pool's shader include gives them (VoxelPool, VoxelPage,
  // voxel_texels, say).
  void bind(vk::PassResources& resources, std::string_view table, std::string_view page,
            std::string_view texel_view) const;
  // The page that holds `slot` and the byte offset of the slot's block in
  // it, for host reads and writes.
  const vk::Buffer& page_of(uint32_t slot) const { return pages_.at(slot / blocks_per_page_); }
  uint64_t offset_of(uint32_t slot) const { return uint64_t(slot % blocks_per_page_) * block_bytes_; }
  // `bytes` of block `slot` from byte `offset` on, to or from the host
  // (device idle).
  void read(uint32_t slot, uint32_t offset, void* out, uint32_t bytes) const;
  void write(uint32_t slot, uint32_t offset, const void* in, uint32_t bytes);

 private:
  // The page table and page 0's texel view, after the pages changed.
  void refresh_views();

  vk::Context* context_ = nullptr;
  std::string name_;
  uint32_t block_bytes_ = 0;
  uint32_t blocks_per_page_ = 0;
  uint32_t capacity_ = 0;
  uint64_t max_bound_bytes_ = 0;
  std::vector<vk::Buffer> pages_;
  vk::TexelView first_texels_;  // declared after pages_: destroyed first
  vk::Buffer table_;
};

}  // namespace semfuse::engine
