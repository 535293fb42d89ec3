#include "engine/map/sparse_volume.h"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/map/map_passes.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

constexpr uint32_t kLocalSize = 64;
// Semantic work items keep a block's slot in 24 bits (shaders/common/
// semantic_work.glsl).
constexpr uint32_t kMaxSlots = 1u << 24;

using map_passes::AssignPush;
using map_passes::CountPush;
using map_passes::KeysPush;
using map_passes::RehashPush;

std::string mib(uint64_t bytes) { return std::to_string((bytes + (1u << 20) - 1) >> 20) + " MiB"; }

uint32_t next_pow2(uint32_t v) { return std::bit_ceil(std::max<uint32_t>(v, 64)); }

// Bytes one pool block costs: its voxels, its slot record, its places on the
// free list and on the collection candidates.
constexpr uint64_t kBytesPerBlock = kBlockBytes + sizeof(SlotRecord) + 2 * sizeof(uint32_t);
// Bytes one table entry costs: the entry and its places on the two lists.
constexpr uint64_t kBytesPerEntry = sizeof(HashEntry) + 2 * sizeof(uint32_t);

}  // namespace

SparseVolume::SparseVolume(vk::Context& context, const SparseVolumeParams& params)
    : context_(&context), params_(params) {
  if (!(params.voxel_size > 0.0f)) throw std::invalid_argument("voxel size must be positive");
  budget_ = params.max_memory_bytes;
  if (budget_ == 0) budget_ = context.limits().device_local_heap_bytes / 4 * 3;
  attached_bytes_per_block_ = params.attached_bytes_per_block;

  voxels_ = BlockPool(context, "voxel", kBlockBytes, params.blocks_per_page, params.max_bound_page_bytes);
  max_blocks_ = static_cast<uint32_t>(std::min<uint64_t>(
      {uint64_t(BlockPool::kMaxPages) * voxels_.blocks_per_page(),
       context.limits().max_storage_buffer_range / sizeof(SlotRecord), kMaxSlots}));
  counters_ = vk::Buffer(context, sizeof(MapCounters), vk::MemoryUse::Device, "map counters");
  counters_readback_ = vk::HostReadback<MapCounters>(context, "map counters readback");
  MapCounters zero{};
  vk::upload(context, counters_, &zero, sizeof(zero));

  rehash_pipeline_ = vk::ComputePipeline(context, map_passes::kRehash);
  plan_assign_pipeline_ = vk::ComputePipeline(context, map_passes::kPlanAssign);
  assign_pipeline_ = vk::ComputePipeline(context, map_passes::kAssignPending);
  finish_assign_pipeline_ = vk::ComputePipeline(context, map_passes::kFinishAssign);
  insert_keys_pipeline_ = vk::ComputePipeline(context, map_passes::kInsertKeys);
  find_keys_pipeline_ = vk::ComputePipeline(context, map_passes::kFindKeys);
  erase_keys_pipeline_ = vk::ComputePipeline(context, map_passes::kEraseKeys);

  const uint32_t table = next_pow2(params.initial_table_entries);
  // A small budget starts with a smaller pool rather than failing at once.
  uint32_t initial_blocks = std::max<uint32_t>(1, params.initial_blocks);
  while (initial_blocks > 64 && bytes_for(initial_blocks, table) > budget_) initial_blocks /= 2;
  if (bytes_for(initial_blocks, table) > budget_) {
    throw std::runtime_error("the sparse volume's smallest start (" + mib(bytes_for(initial_blocks, table)) +
                             ") is over " + budget_text());
  }
  // Start from an empty table, then grow it and the pool to their first sizes.
  table_capacity_ = 0;
  rehash(table);
  grow_pool(initial_blocks, 0);
}

std::vector<vk::SpecializationConstant> SparseVolume::voxel_pool_constants() const {
  return {{0, voxels_.blocks_per_page()}, {2, static_cast<uint32_t>(voxels_.access())}};
}

vk::PassResources SparseVolume::resources() const {
  vk::PassResources r;
  r.set("BlockHashTable", table_.whole())
      .set("MapCounters", counters_.whole())
      .set("Pending", pending_.whole())
      .set("Touched", touched_.whole())
      .set("Slots", slots_.whole())
      .set("FreeSlots", free_slots_.whole())
      .set("Candidates", candidates_.whole());
  voxels_.bind(r, "VoxelPool", "VoxelPage", "voxel_texels");
  if (layer_rows_) r.set("LayerRows", layer_rows_->page_table()).set("LayerRowsPage", layer_rows_->first_page());
  return r;
}

uint64_t SparseVolume::bytes_for(uint64_t blocks, uint64_t table_entries) const {
  return blocks * (kBytesPerBlock + attached_bytes_per_block_) + table_entries * kBytesPerEntry;
}

uint64_t SparseVolume::blocks_within_budget() const {
  const uint64_t table = uint64_t(table_capacity_) * kBytesPerEntry;
  if (budget_ <= table) return 0;
  return std::min<uint64_t>((budget_ - table) / (kBytesPerBlock + attached_bytes_per_block_), max_blocks_);
}

std::string SparseVolume::budget_text() const {
  if (!params_.budget_text.empty()) return params_.budget_text;
  return "the memory budget of " + mib(budget_) + " (--max-memory)";
}

std::string SparseVolume::total_bytes_text(uint64_t bytes) const {
  std::string s = mib(bytes) + " in all";
  if (attached_bytes_per_block_ > 0) {
    s += ", with " + std::to_string(attached_bytes_per_block_) + " bytes a block of semantic or other attached state";
  }
  return s;
}

void SparseVolume::attach_block_state(uint64_t bytes_per_block) {
  attached_sum_ += bytes_per_block;
  attached_bytes_per_block_ = std::max(params_.attached_bytes_per_block, attached_sum_);
  const uint64_t bytes = bytes_for(block_capacity_, table_capacity_);
  if (bytes > budget_) {
    throw std::runtime_error("the sparse volume's " + std::to_string(block_capacity_) + " blocks with " +
                             std::to_string(attached_bytes_per_block_) + " bytes of other state each need " +
                             mib(bytes) + ", over " + budget_text());
  }
}

void SparseVolume::attach_layer_rows() {
  if (layer_rows_) return;
  attach_block_state(kLayerRowBytes);
  layer_rows_ = std::make_unique<BlockPool>(*context_, "layer rows", kLayerRowBytes);
  layer_rows_->grow(block_capacity_);
}

void SparseVolume::read_voxels(uint32_t slot, HostVoxel* out) const {
  std::vector<uint32_t> words(kBlockBytes / 4);
  voxels_.read(slot, 0, words.data(), kBlockBytes);
  for (uint32_t i = 0; i < kBlockVoxels; ++i) {
    out[i].tsdf = voxel_sample_tsdf(words[i]);
    out[i].weight = voxel_sample_weight(words[i]);
    out[i].rgba = words[kBlockVoxels + i];
  }
}

void SparseVolume::write_voxels(uint32_t slot, const HostVoxel* in) {
  std::vector<uint32_t> words(kBlockBytes / 4);
  for (uint32_t i = 0; i < kBlockVoxels; ++i) {
    words[i] = pack_voxel_sample(in[i].tsdf, in[i].weight);
    words[kBlockVoxels + i] = in[i].rgba;
  }
  voxels_.write(slot, 0, words.data(), kBlockBytes);
}

uint64_t SparseVolume::device_bytes() const {
  return uint64_t(block_capacity_) * kBytesPerBlock + uint64_t(table_capacity_) * kBytesPerEntry;
}

void SparseVolume::record_reset_pass_counters(vk::CommandRecorder& rec) const {
  // new_count .. free_before. free_count and gc_candidates persist across
  // submissions; the dispatch arguments are rewritten before each use.
  rec.fill(counters_, 0, offsetof(MapCounters, new_count),
           offsetof(MapCounters, gc_candidates) - offsetof(MapCounters, new_count));
}

void SparseVolume::record_counters_readback(vk::CommandRecorder& rec) const { counters_readback_.record(rec, counters_); }

MapCounters SparseVolume::last_counters() const { return counters_readback_.read(); }

bool SparseVolume::reserve_table_entries(uint32_t expected_new_entries) {
  const double limit = params_.max_table_load * table_capacity_;
  if (occupied_entries_ + static_cast<double>(expected_new_entries) <= limit) return false;
  uint32_t capacity = table_capacity_;
  // Size for the live keys (tombstones vanish in a rehash) plus the new ones.
  while (live_blocks_ + static_cast<double>(expected_new_entries) > params_.max_table_load * capacity) {
    capacity *= 2;
  }
  rehash(capacity);
  return true;
}

void SparseVolume::rehash(uint32_t new_capacity) {
  new_capacity = next_pow2(new_capacity);
  const uint64_t bytes = bytes_for(block_capacity_, new_capacity);
  if (table_capacity_ != 0 && bytes > budget_) {
    throw std::runtime_error("the block hash table must grow to " + std::to_string(new_capacity) +
                             " entries (" + total_bytes_text(bytes) + "), over " + budget_text() +
                             "; raise --max-memory or use a larger voxel size");
  }
  if (new_capacity * sizeof(HashEntry) > context_->limits().max_storage_buffer_range) {
    throw std::runtime_error("the block hash table would need " + std::to_string(new_capacity) +
                             " entries, more than one storage binding holds on this device");
  }
  vk::Buffer table(*context_, uint64_t(new_capacity) * sizeof(HashEntry), vk::MemoryUse::Device, "block hash table");
  vk::Buffer pending(*context_, uint64_t(new_capacity) * sizeof(uint32_t), vk::MemoryUse::Device, "pending entries");
  vk::Buffer touched(*context_, uint64_t(new_capacity) * sizeof(uint32_t), vk::MemoryUse::Device, "touched entries");

  vk::CommandRecorder rec(*context_, 0);
  rec.begin();
  rec.fill(table, 0xFFFFFFFFu);  // every entry: empty key, unassigned slot
  rec.fill(counters_, 0, offsetof(MapCounters, new_count), sizeof(uint32_t) * 3);  // new, touched, probe overflows
  rec.barrier();
  if (table_capacity_ > 0) {
    vk::PassResources r = resources();
    r.set("BlockHashTable", table.whole()).set("OldTable", table_.whole()).set("Pending", pending.whole());
    rec.dispatch(rehash_pipeline_, r, RehashPush{table_capacity_, new_capacity},
                 vk::grid_for(*context_, table_capacity_, kLocalSize));
  }
  record_counters_readback(rec);
  rec.submit_and_wait();
  const MapCounters c = last_counters();
  if (c.probe_overflows != 0) {
    throw std::logic_error("rehash into " + std::to_string(new_capacity) + " entries lost " +
                           std::to_string(c.probe_overflows) + " keys to the probe limit");
  }
  table_ = std::move(table);
  pending_ = std::move(pending);
  touched_ = std::move(touched);
  table_capacity_ = new_capacity;
  occupied_entries_ = live_blocks_ + c.new_count;
}

int32_t SparseVolume::grow_pool(uint32_t new_capacity, int32_t free_now) {
  new_capacity = std::min(new_capacity, max_blocks_);
  if (new_capacity <= block_capacity_) {
    throw std::runtime_error("the block pool is at its limit of " + std::to_string(block_capacity_) +
                             " blocks on this device; use a larger voxel size");
  }
  const uint64_t bytes = bytes_for(new_capacity, table_capacity_);
  if (bytes > budget_) {
    throw std::runtime_error("the block pool must grow to " + std::to_string(new_capacity) + " blocks (" +
                             total_bytes_text(bytes) + "), over " + budget_text() +
                             "; raise --max-memory or use a larger voxel size");
  }
  const uint32_t old_capacity = block_capacity_;
  free_now = std::max(free_now, 0);

  voxels_.grow(new_capacity);  // weight 0: unobserved
  if (layer_rows_) layer_rows_->grow(new_capacity);  // generation 0: never assigned
  vk::Buffer slots(*context_, uint64_t(new_capacity) * sizeof(SlotRecord), vk::MemoryUse::Device, "slot records");
  vk::Buffer free_slots(*context_, uint64_t(new_capacity) * sizeof(uint32_t), vk::MemoryUse::Device, "free slots");
  vk::Buffer candidates(*context_, uint64_t(new_capacity) * sizeof(uint32_t), vk::MemoryUse::Device,
                        "collection candidates");

  vk::CommandRecorder rec(*context_, 0);
  rec.begin();
  rec.fill(slots, 0);
  rec.barrier();
  if (old_capacity > 0) {
    rec.copy(slots_, 0, slots, 0, uint64_t(old_capacity) * sizeof(SlotRecord));
    rec.copy(free_slots_, 0, free_slots, 0, uint64_t(free_now) * sizeof(uint32_t));
    rec.copy(candidates_, 0, candidates, 0, uint64_t(old_capacity) * sizeof(uint32_t));
  }
  rec.barrier();
  rec.submit_and_wait();

  // New slots go on top of the free list, highest first, so pops hand out
  // ascending slots.
  std::vector<uint32_t> added;
  added.reserve(new_capacity - old_capacity);
  for (uint32_t s = new_capacity; s-- > old_capacity;) added.push_back(s);
  vk::upload(*context_, free_slots, added.data(), added.size() * sizeof(uint32_t),
             uint64_t(free_now) * sizeof(uint32_t));
  slots_ = std::move(slots);
  free_slots_ = std::move(free_slots);
  candidates_ = std::move(candidates);
  block_capacity_ = new_capacity;
  const int32_t free_count = free_now + static_cast<int32_t>(added.size());
  vk::upload(*context_, counters_, &free_count, sizeof(free_count), offsetof(MapCounters, free_count));
  return free_count;
}

int32_t SparseVolume::reserve_free_blocks(uint32_t needed, int32_t free_now) {
  if (free_now >= static_cast<int64_t>(needed)) return free_now;
  const uint64_t shortfall = needed - std::max(free_now, 0);
  // Grow geometrically so growth stays rare, but never past the budget when
  // the exact need would still fit.
  uint64_t target = std::max<uint64_t>(block_capacity_ + shortfall, uint64_t(block_capacity_) * 3 / 2);
  if (bytes_for(target, table_capacity_) > budget_) {
    target = std::max<uint64_t>(block_capacity_ + shortfall, blocks_within_budget());
  }
  const uint64_t limit = max_blocks_;
  if (block_capacity_ + shortfall > limit) {
    throw std::runtime_error("the block pool would need " + std::to_string(block_capacity_ + shortfall) +
                             " blocks, over this device's limit of " + std::to_string(limit) +
                             " (the slot records and the hash table are single bindings); use a larger voxel size");
  }
  return grow_pool(static_cast<uint32_t>(std::min(target, limit)), free_now);
}

void SparseVolume::record_plan_and_assign(vk::CommandRecorder& rec) const {
  const vk::PassResources r = resources();
  rec.dispatch(plan_assign_pipeline_, r, vk::Grid{1, 1, 1});
  rec.barrier();
  rec.dispatch_indirect(assign_pipeline_, r, AssignPush{0, 0, 0, 1}, counters_, offsetof(MapCounters, assign_args));
  rec.barrier();
}

int32_t SparseVolume::reserve_headroom(uint32_t wanted, int32_t free_now) {
  if (free_now >= static_cast<int64_t>(wanted)) return free_now;
  const uint64_t limit = max_blocks_;
  // Geometrically, as reserve_free_blocks grows: growing by the shortfall
  // alone grew the pool a few blocks nearly every frame (389 times on a
  // 1,500-frame scan), and each growth reallocates a pool's last page.
  const uint64_t shortfall = wanted - std::max(free_now, 0);
  uint64_t target =
      std::min<uint64_t>(std::max<uint64_t>(block_capacity_ + shortfall, uint64_t(block_capacity_) * 3 / 2), limit);
  // Near the budget, the most it allows, in one step: halving the step
  // until it fitted reallocated the last page (hundreds of MB with class
  // state) six times in a row at the budget's edge, and on lavapipe each
  // left the heap a page larger.
  if (bytes_for(target, table_capacity_) > budget_) target = std::min<uint64_t>(target, blocks_within_budget());
  if (target <= block_capacity_) return free_now;
  return grow_pool(static_cast<uint32_t>(target), free_now);
}

void SparseVolume::record_assign_pending(vk::CommandRecorder& rec, uint32_t first, uint32_t count,
                                         int32_t free_top) const {
  if (count == 0) return;
  const vk::PassResources r = resources();
  rec.dispatch(assign_pipeline_, r, AssignPush{first, count, free_top, 0}, vk::grid_for(*context_, count, kLocalSize));
  rec.barrier();
  rec.dispatch(finish_assign_pipeline_, r, CountPush{count}, vk::Grid{1, 1, 1});
  rec.barrier();
}

void SparseVolume::note_inserted(uint32_t new_entries) {
  live_blocks_ += new_entries;
  occupied_entries_ += new_entries;
}

void SparseVolume::note_freed(uint32_t freed_blocks) { live_blocks_ -= freed_blocks; }

void SparseVolume::write_blocks(const std::vector<DownloadedBlock>& blocks) {
  if (blocks.empty()) return;
  const uint32_t n = static_cast<uint32_t>(blocks.size());
  std::vector<int32_t> keys(4 * size_t(n));
  for (uint32_t i = 0; i < n; ++i) {
    keys[4 * i] = blocks[i].coord.x;
    keys[4 * i + 1] = blocks[i].coord.y;
    keys[4 * i + 2] = blocks[i].coord.z;
    keys[4 * i + 3] = 0;
  }
  reserve_table_entries(n);
  vk::Buffer key_buffer(*context_, keys.size() * sizeof(int32_t), vk::MemoryUse::Device, "write keys");
  vk::upload(*context_, key_buffer, keys.data(), keys.size() * sizeof(int32_t));
  vk::Buffer entries(*context_, n * sizeof(int32_t), vk::MemoryUse::Device, "write entries");
  vk::Buffer slots(*context_, n * sizeof(uint32_t), vk::MemoryUse::Readback, "write slots");
  vk::CommandRecorder rec(*context_, 0);
  rec.begin();
  record_reset_pass_counters(rec);
  rec.barrier();
  record_insert_keys(rec, key_buffer, n, entries);
  record_counters_readback(rec);
  rec.submit_and_wait();
  const MapCounters c = last_counters();
  if (c.probe_overflows != 0 || c.out_of_range != 0) {
    throw std::runtime_error("write_blocks: " + std::to_string(c.out_of_range) + " block coordinates out of range, " +
                             std::to_string(c.probe_overflows) + " inserts over the probe limit");
  }
  note_inserted(c.new_count);
  const int32_t free_top = reserve_free_blocks(c.new_count, c.free_count);
  rec.begin();
  record_assign_pending(rec, 0, c.new_count, free_top);
  record_find_keys(rec, key_buffer, n, slots);
  rec.host_barrier();
  rec.submit_and_wait();
  slots.invalidate();
  for (uint32_t i = 0; i < n; ++i) {
    if (blocks[i].voxels.size() != kBlockVoxels) throw std::invalid_argument("write_blocks: a block needs 512 voxels");
    write_voxels(slots.data<uint32_t>()[i], blocks[i].voxels.data());
  }
}

std::vector<std::pair<BlockCoord, uint32_t>> SparseVolume::download_block_slots() const {
  std::vector<HashEntry> entries(table_capacity_);
  vk::download(*context_, table_, entries.data(), entries.size() * sizeof(HashEntry));
  std::vector<std::pair<BlockCoord, uint32_t>> out;
  for (const HashEntry& e : entries) {
    if ((e.key >> 63) != 0 || e.slot == kSlotUnassigned) continue;
    out.emplace_back(unpack_block_key(e.key), e.slot);
  }
  return out;
}

std::vector<DownloadedBlock> SparseVolume::download_blocks() const {
  std::vector<DownloadedBlock> out;
  for (const auto& [coord, slot] : download_block_slots()) {
    DownloadedBlock b;
    b.coord = coord;
    b.slot = slot;
    b.voxels.resize(kBlockVoxels);
    read_voxels(slot, b.voxels.data());
    out.push_back(std::move(b));
  }
  return out;
}

void SparseVolume::record_insert_keys(vk::CommandRecorder& rec, const vk::Buffer& keys, uint32_t count,
                                      const vk::Buffer& entry_out) const {
  vk::PassResources r = resources();
  r.set("Keys", keys.whole()).set("EntryOut", entry_out.whole());
  rec.dispatch(insert_keys_pipeline_, r, KeysPush{count, table_capacity_}, vk::grid_for(*context_, count, kLocalSize));
  rec.barrier();
}

void SparseVolume::record_find_keys(vk::CommandRecorder& rec, const vk::Buffer& keys, uint32_t count,
                                    const vk::Buffer& slot_out) const {
  vk::PassResources r = resources();
  r.set("Keys", keys.whole()).set("SlotOut", slot_out.whole());
  rec.dispatch(find_keys_pipeline_, r, KeysPush{count, table_capacity_}, vk::grid_for(*context_, count, kLocalSize));
  rec.barrier();
}

void SparseVolume::record_erase_keys(vk::CommandRecorder& rec, const vk::Buffer& keys, uint32_t count) const {
  vk::PassResources r = resources();
  r.set("Keys", keys.whole());
  rec.dispatch(erase_keys_pipeline_, r, KeysPush{count, table_capacity_}, vk::grid_for(*context_, count, kLocalSize));
  rec.barrier();
}

}  // namespace semfuse::engine
