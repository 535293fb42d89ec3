#pragma once
// The sparse voxel volume on the GPU: 8x8x8-voxel blocks in a block pool
// with a free list, found through a hash table from block coordinates to pool
// slots. The voxels live in a BlockPool (engine/map/block_pool.h): pages
// reached through their device addresses, so the pool is bound by memory,
// not by bindings. The volume owns the map's buffers and its growth: the
// table is rehashed into a larger one before it passes its load limit, the
// pool grows when the free list runs short, both within a memory budget;
// past the budget a run stops with an error that says what to change, never
// with silent loss.
//
// Passes that modify the map (allocation in engine/fusion, garbage
// collection, the batch operations below) share its counters buffer; the
// host reads the counters after each submission and calls the growth
// functions between submissions, when the device is idle.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/map/block_pool.h"
#include "engine/map/map_types.h"
#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"
#include "engine/vk/host_readback.h"
#include "engine/vk/pipeline.h"

namespace semfuse::engine {

struct SparseVolumeParams {
  float voxel_size = 0.02f;          // metres
  uint32_t initial_blocks = 8192;    // pool capacity at start; grows on demand
  uint32_t initial_table_entries = 1u << 15;  // rounded up to a power of two
  uint32_t blocks_per_page = 0;      // blocks per voxel page; 0: as many as one page holds (BlockPool)
  uint64_t max_bound_page_bytes = 0; // the largest voxel page reached through its bindings; 0: one binding
  uint64_t max_memory_bytes = 0;     // 0: 75% of the largest device-local heap
  // Bytes that attached state (the voxel layers': semantic fusion's class
  // confidences, their row generations) will keep per pool block, all of it,
  // known up front so the first pool is sized within the budget with it.
  // Each attach_block_state adds its part; the larger of the two counts.
  uint64_t attached_bytes_per_block = 0;
  double max_table_load = 0.5;       // rehash before live + tombstones pass this
  // How errors name the budget, e.g. "the 990.0 MiB the memory budget
  // leaves the volume"; empty: "the memory budget of N MiB (--max-memory)".
  std::string budget_text;
};

// A block as the host sees it after download (tests, debugging, export).
struct DownloadedBlock {
  BlockCoord coord;
  uint32_t slot = 0;
  std::vector<HostVoxel> voxels;  // kBlockVoxels, x fastest, then y, then z
};

class SparseVolume {
 public:
  SparseVolume(vk::Context& context, const SparseVolumeParams& params);

  vk::Context& context() const { return *context_; }
  float voxel_size() const { return params_.voxel_size; }

  // The map's buffers under the names its passes' shaders give them
  // (BlockHashTable, MapCounters, Pending, Touched, Slots, FreeSlots,
  // Candidates, VoxelPool, and LayerRows once attached): what any pass over
  // the volume binds from it.
  vk::PassResources resources() const;

  const vk::Buffer& hash_table() const { return table_; }
  uint32_t hash_capacity() const { return table_capacity_; }
  const vk::Buffer& pending_entries() const { return pending_; }   // inserted, awaiting a slot
  const vk::Buffer& touched_entries() const { return touched_; }   // touched by the current pass
  // The voxels (shaders/common/voxel_pool.glsl).
  const BlockPool& voxel_pool() const { return voxels_; }
  const vk::Buffer& slot_records() const { return slots_; }
  const vk::Buffer& free_slots() const { return free_slots_; }
  // Slots changed since the last garbage collection (engine/fusion).
  const vk::Buffer& collection_candidates() const { return candidates_; }
  const vk::Buffer& counters() const { return counters_; }
  uint32_t block_capacity() const { return block_capacity_; }
  // The most blocks the volume may ever hold on this device, whatever the
  // budget: the slot records and the hash table are single bindings, and
  // semantic work items keep a slot in 24 bits.
  uint32_t max_blocks() const { return max_blocks_; }
  uint32_t blocks_per_page() const { return voxels_.blocks_per_page(); }
  // Voxel pages in use.
  uint32_t page_count() const { return voxels_.page_count(); }
  // How shaders reach the voxels now (specialisation constant 2): passes
  // rebuild their pipelines when it changes.
  PoolAccess voxel_access() const { return voxels_.access(); }
  // Specialisation constants every pass over the voxels needs.
  std::vector<vk::SpecializationConstant> voxel_pool_constants() const;

  // Zeroes the per-submission counters (free_count and the collection
  // candidates persist).
  void record_reset_pass_counters(vk::CommandRecorder& rec) const;
  // Copies the counters where the host can read them after the submission.
  void record_counters_readback(vk::CommandRecorder& rec) const;
  MapCounters last_counters() const;

  // Rehashes into a larger table when `expected_new_entries` more entries
  // would pass the load limit. Device must be idle. Returns whether it did.
  bool reserve_table_entries(uint32_t expected_new_entries);
  // Rebuilds the table at `new_capacity` entries (a power of two). Entries
  // still without a slot go back on the pending list; the touched list is
  // emptied, since its entry indices refer to the old table.
  void rehash(uint32_t new_capacity);

  // Makes at least `needed` slots free, growing the pool within the budget.
  // `free_now` is counters.free_count as last read; returns the free count
  // after growth. Device must be idle.
  int32_t reserve_free_blocks(uint32_t needed, int32_t free_now);
  // The same for headroom ahead of need: grows only as far as the budget
  // and max_blocks() allow, and never throws for lack of room.
  int32_t reserve_headroom(uint32_t wanted, int32_t free_now);

  // Slot assignment planned on the device, without a host round trip:
  // plan_assign gives as many pending entries a slot as the free list holds
  // and sizes the indirect dispatches (integration's too); the host checks
  // counters.assigned_count < new_count afterwards and repairs.
  void record_plan_and_assign(vk::CommandRecorder& rec) const;
  // Host-driven: gives pending entries [first, first + count) a slot each,
  // taking them from the top of a free list `free_top` long.
  void record_assign_pending(vk::CommandRecorder& rec, uint32_t first, uint32_t count, int32_t free_top) const;

  // Host bookkeeping after each allocation and collection.
  void note_inserted(uint32_t new_entries);
  void note_freed(uint32_t freed_blocks);
  uint32_t live_blocks() const { return live_blocks_; }
  uint32_t occupied_entries() const { return occupied_entries_; }

  // The map's own device memory (table, pool and their lists), attached
  // state not included.
  uint64_t device_bytes() const;
  uint64_t memory_budget() const { return budget_; }
  // Counts `bytes_per_block` more of attached state per pool block against
  // the budget from now on (each voxel layer attaches its own). Throws,
  // naming --max-memory, when the pool as it stands is then over the budget.
  void attach_block_state(uint64_t bytes_per_block);
  // The voxel layers' row generations (engine/fusion/voxel_layer.h): one
  // word per x-row of a block, the slot generation its layer state belongs
  // to (shaders/common/layer_rows.glsl), grown with the pool. The first call
  // creates them and attaches their kLayerRowBytes a block; later ones do
  // nothing.
  void attach_layer_rows();
  // Null until attach_layer_rows.
  const BlockPool* layer_rows() const { return layer_rows_.get(); }

  // Allocates the given blocks (where new) and overwrites their voxels: how
  // tests and tools build a volume from known TSDF values. Device must be idle.
  void write_blocks(const std::vector<DownloadedBlock>& blocks);

  // All allocated blocks with their voxels (device must be idle).
  std::vector<DownloadedBlock> download_blocks() const;
  // Every live (coordinate, slot) pair, read from the hash table.
  std::vector<std::pair<BlockCoord, uint32_t>> download_block_slots() const;

  // Batch operations on explicit keys (block coordinates as int4 x,y,z,_),
  // used by tests and tools. Each records into `rec`; `entry_out` (optional
  // for insert) receives the entry index per key or -1 on probe overflow,
  // `slot_out` the slot per key or kSlotUnassigned when absent.
  void record_insert_keys(vk::CommandRecorder& rec, const vk::Buffer& keys, uint32_t count,
                          const vk::Buffer& entry_out) const;
  void record_find_keys(vk::CommandRecorder& rec, const vk::Buffer& keys, uint32_t count,
                        const vk::Buffer& slot_out) const;
  void record_erase_keys(vk::CommandRecorder& rec, const vk::Buffer& keys, uint32_t count) const;

 private:
  // What a pool of `blocks` and a table of `table_entries` cost against the
  // budget, the attached state included.
  uint64_t bytes_for(uint64_t blocks, uint64_t table_entries) const;
  // The most pool blocks the budget holds beside the table as it stands.
  uint64_t blocks_within_budget() const;
  // How budget errors name the budget (SparseVolumeParams::budget_text).
  std::string budget_text() const;
  // "N MiB in all", naming the attached state when there is some: how
  // budget errors state what a pool of some size would cost.
  std::string total_bytes_text(uint64_t bytes) const;
  void read_voxels(uint32_t slot, HostVoxel* out) const;
  void write_voxels(uint32_t slot, const HostVoxel* in);
  int32_t grow_pool(uint32_t new_capacity, int32_t free_now);

  vk::Context* context_;
  SparseVolumeParams params_;
  uint64_t budget_ = 0;
  uint64_t attached_bytes_per_block_ = 0;  // what the budget counts: max(params, attached_sum_)
  uint64_t attached_sum_ = 0;

  uint32_t table_capacity_ = 0;
  vk::Buffer table_;
  vk::Buffer pending_;
  vk::Buffer touched_;

  uint32_t block_capacity_ = 0;
  uint32_t max_blocks_ = 0;
  BlockPool voxels_;
  std::unique_ptr<BlockPool> layer_rows_;
  vk::Buffer slots_;
  vk::Buffer free_slots_;
  vk::Buffer candidates_;

  vk::Buffer counters_;
  vk::HostReadback<MapCounters> counters_readback_;

  vk::ComputePipeline rehash_pipeline_;
  vk::ComputePipeline plan_assign_pipeline_;
  vk::ComputePipeline assign_pipeline_;
  vk::ComputePipeline finish_assign_pipeline_;
  vk::ComputePipeline insert_keys_pipeline_;
  vk::ComputePipeline find_keys_pipeline_;
  vk::ComputePipeline erase_keys_pipeline_;

  uint32_t live_blocks_ = 0;
  uint32_t occupied_entries_ = 0;  // live keys + tombstones
};

}  // namespace semfuse::engine
