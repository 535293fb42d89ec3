// The block hash table under load, against std::unordered_map: over a
// million inserts with duplicates inside and across batches, keys forced to
// collide in the same buckets, erases, table rehashes and pool growth. No key
// may be lost, duplicated, or change its slot while it lives.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "engine/map/sparse_volume.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

using engine::BlockCoord;
using engine::kSlotUnassigned;
using engine::SparseVolume;
using engine::vk::Buffer;
using engine::vk::CommandRecorder;
using engine::vk::MemoryUse;

struct Key4 {
  int32_t x, y, z, w;
};

uint64_t key_of(const BlockCoord& c) { return engine::pack_block_key(c); }

class HashStress : public GpuTest {
 protected:
  // Inserts `batch` and assigns slots. Copies of one key must all report the
  // same table entry, whichever invocation won the insert.
  void insert(SparseVolume& volume, const std::vector<BlockCoord>& batch) {
    volume.reserve_table_entries(static_cast<uint32_t>(batch.size()));
    const uint32_t n = static_cast<uint32_t>(batch.size());
    Buffer keys = upload_keys(batch);
    Buffer entries(ctx(), n * sizeof(int32_t), MemoryUse::Device, "entries out");
    CommandRecorder rec(ctx());
    rec.begin();
    volume.record_reset_pass_counters(rec);
    rec.barrier();
    volume.record_insert_keys(rec, keys, n, entries);
    volume.record_counters_readback(rec);
    rec.submit_and_wait();
    const engine::MapCounters c = volume.last_counters();
    ASSERT_EQ(c.probe_overflows, 0u);
    ASSERT_EQ(c.out_of_range, 0u);
    std::vector<int32_t> entry_of(n);
    engine::vk::download(ctx(), entries, entry_of.data(), n * sizeof(int32_t));
    std::unordered_map<uint64_t, int32_t> first_entry;
    for (uint32_t i = 0; i < n; ++i) {
      ASSERT_GE(entry_of[i], 0);
      auto [it, added] = first_entry.emplace(key_of(batch[i]), entry_of[i]);
      ASSERT_EQ(it->second, entry_of[i]) << "one key landed in two entries";
    }
    volume.note_inserted(c.new_count);
    const int32_t free_top = volume.reserve_free_blocks(c.new_count, c.free_count);
    rec.begin();
    volume.record_assign_pending(rec, 0, c.new_count, free_top);
    volume.record_counters_readback(rec);
    rec.submit_and_wait();
    inserted_total_ += n;
    new_total_ += c.new_count;
  }

  std::vector<uint32_t> find(SparseVolume& volume, const std::vector<BlockCoord>& batch) {
    const uint32_t n = static_cast<uint32_t>(batch.size());
    Buffer keys = upload_keys(batch);
    Buffer slots(ctx(), n * sizeof(uint32_t), MemoryUse::Device, "slots out");
    CommandRecorder rec(ctx());
    rec.begin();
    volume.record_find_keys(rec, keys, n, slots);
    rec.submit_and_wait();
    std::vector<uint32_t> out(n);
    engine::vk::download(ctx(), slots, out.data(), n * sizeof(uint32_t));
    return out;
  }

  void erase(SparseVolume& volume, const std::vector<BlockCoord>& batch) {
    const uint32_t n = static_cast<uint32_t>(batch.size());
    Buffer keys = upload_keys(batch);
    CommandRecorder rec(ctx());
    rec.begin();
    volume.record_reset_pass_counters(rec);
    rec.barrier();
    volume.record_erase_keys(rec, keys, n);
    volume.record_counters_readback(rec);
    rec.submit_and_wait();
    volume.note_freed(volume.last_counters().freed_count);
  }

  Buffer upload_keys(const std::vector<BlockCoord>& batch) {
    std::vector<Key4> k(batch.size());
    for (size_t i = 0; i < batch.size(); ++i) k[i] = {batch[i].x, batch[i].y, batch[i].z, 0};
    Buffer keys(ctx(), std::max<size_t>(1, k.size()) * sizeof(Key4), MemoryUse::Device, "keys");
    engine::vk::upload(ctx(), keys, k.data(), k.size() * sizeof(Key4));
    return keys;
  }

  uint64_t inserted_total_ = 0;
  uint64_t new_total_ = 0;
};

TEST_F(HashStress, MillionInsertsWithCollisionsDuplicatesAndErases) {
  engine::SparseVolumeParams params;
  params.initial_table_entries = 1024;
  params.initial_blocks = 1024;
  params.blocks_per_page = 16384;  // several pages: the pool grows across them
  SparseVolume volume(ctx(), params);
  const uint32_t first_capacity = volume.hash_capacity();

  std::mt19937_64 rng(12345);
  std::unordered_map<uint64_t, uint32_t> truth;  // key -> slot
  std::vector<BlockCoord> live;

  // Keys that all hash to bucket 7 of the first table: a worst-case cluster.
  std::vector<BlockCoord> colliding;
  for (int32_t x = -2000; x < 2000 && colliding.size() < 40; ++x) {
    for (int32_t y = -50; y < 50 && colliding.size() < 40; ++y) {
      BlockCoord c{x, y, 3};
      if ((engine::block_hash(c) & (first_capacity - 1)) == 7) colliding.push_back(c);
    }
  }
  ASSERT_EQ(colliding.size(), 40u);

  const int batches = 24;
  for (int b = 0; b < batches; ++b) {
    std::vector<BlockCoord> batch;
    if (b == 0) batch = colliding;
    // Fresh keys in a compact region (neighbouring blocks, like a scan's).
    std::uniform_int_distribution<int32_t> coord(-40, 40);
    while (batch.size() < 40000) batch.push_back({coord(rng), coord(rng), coord(rng) / 4});
    // Duplicates of keys already in the table, and of keys in this batch.
    for (int i = 0; i < 2000 && !live.empty(); ++i) batch.push_back(live[rng() % live.size()]);
    const size_t fresh = batch.size();
    for (size_t i = 0; i < 2000; ++i) batch.push_back(batch[rng() % fresh]);
    std::shuffle(batch.begin(), batch.end(), rng);

    ASSERT_NO_FATAL_FAILURE(insert(volume, batch));

    // Every key of the batch is present; keys seen before kept their slot.
    const std::vector<uint32_t> slots = find(volume, batch);
    for (size_t i = 0; i < batch.size(); ++i) {
      ASSERT_NE(slots[i], kSlotUnassigned) << "key lost in batch " << b;
      auto [it, added] = truth.emplace(key_of(batch[i]), slots[i]);
      if (added) {
        live.push_back(batch[i]);
      } else {
        ASSERT_EQ(it->second, slots[i]) << "slot changed in batch " << b;
      }
    }

    // Erase a tenth of the live keys (with duplicates in the erase batch).
    std::vector<BlockCoord> doomed;
    std::shuffle(live.begin(), live.end(), rng);
    const size_t erase_count = live.size() / 10;
    doomed.assign(live.end() - erase_count, live.end());
    live.resize(live.size() - erase_count);
    for (size_t i = 0; i < 500 && !doomed.empty(); ++i) doomed.push_back(doomed[rng() % erase_count]);
    erase(volume, doomed);
    for (const auto& c : doomed) truth.erase(key_of(c));
    const std::vector<uint32_t> gone = find(volume, doomed);
    for (uint32_t s : gone) ASSERT_EQ(s, kSlotUnassigned) << "erased key still found";
  }

  EXPECT_GE(inserted_total_, 1000000u);
  EXPECT_GT(volume.hash_capacity(), first_capacity) << "the test should force rehashes";
  EXPECT_GT(volume.block_capacity(), params.initial_blocks) << "the test should force pool growth";

  // Whole-table check: each live key exactly once, slots unique, same map.
  const auto pairs = volume.download_block_slots();
  std::unordered_set<uint64_t> seen;
  std::unordered_set<uint32_t> slots;
  for (const auto& [coord, slot] : pairs) {
    ASSERT_TRUE(seen.insert(key_of(coord)).second) << "duplicate key in the table";
    ASSERT_TRUE(slots.insert(slot).second) << "two keys share a slot";
    auto it = truth.find(key_of(coord));
    ASSERT_NE(it, truth.end()) << "table holds a key the reference does not";
    EXPECT_EQ(it->second, slot);
  }
  EXPECT_EQ(pairs.size(), truth.size());
  EXPECT_EQ(volume.live_blocks(), truth.size());
}

}  // namespace
}  // namespace semfuse::test
