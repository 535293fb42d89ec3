#pragma once
// Host mirrors of the structs the map's shaders share (shaders/common/
// block_hash.glsl, voxel_pool.glsl, map_state.glsl). Layouts must match
// std430 byte for byte; the static_asserts pin the sizes.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace semfuse::engine {

inline constexpr uint32_t kBlockSide = 8;
inline constexpr uint32_t kBlockVoxels = kBlockSide * kBlockSide * kBlockSide;

// A block's bytes in a page: 512 sample words (TSDF and weight), 512 RGBA8.
inline constexpr uint32_t kBlockBytes = kBlockVoxels * 8;
// A block's voxel-layer row generations: a word per x-row of 8 voxels
// (SparseVolume::attach_layer_rows).
inline constexpr uint32_t kLayerRowBytes = kBlockSide * kBlockSide * sizeof(uint32_t);

// A voxel's sample word (voxel_pool.glsl): the TSDF in [-1, 1] as 16-bit
// fixed point in the low half (two's complement, 32767 = 1), the weight, a
// whole number up to kMaxVoxelWeight, in the high half. Sixteen bits hold
// the TSDF to 3e-5 of the truncation band, as KinectFusion-style systems
// keep it, and make a voxel 8 bytes instead of 12.
inline constexpr float kTsdfSteps = 32767.0f;
inline constexpr uint32_t kMaxVoxelWeight = 65535;

inline uint32_t pack_voxel_sample(float tsdf, float weight) {
  const float steps = std::nearbyint(std::clamp(tsdf, -1.0f, 1.0f) * kTsdfSteps);
  const uint32_t w = static_cast<uint32_t>(std::clamp(weight, 0.0f, static_cast<float>(kMaxVoxelWeight)));
  return (static_cast<uint32_t>(static_cast<int32_t>(steps)) & 0xFFFFu) | (w << 16);
}
inline float voxel_sample_tsdf(uint32_t word) {
  return static_cast<float>(static_cast<int16_t>(word & 0xFFFFu)) / kTsdfSteps;
}
inline float voxel_sample_weight(uint32_t word) { return static_cast<float>(word >> 16); }

inline constexpr uint64_t kHashEmptyKey = 0xFFFFFFFFFFFFFFFFull;
inline constexpr uint64_t kHashTombstoneKey = 0xFFFFFFFFFFFFFFFEull;
inline constexpr uint32_t kSlotUnassigned = 0xFFFFFFFFu;
inline constexpr int32_t kBlockCoordLimit = 1 << 20;

struct BlockCoord {
  int32_t x = 0, y = 0, z = 0;
  friend bool operator==(const BlockCoord&, const BlockCoord&) = default;
};

inline uint64_t pack_block_key(BlockCoord c) {
  const uint64_t ux = static_cast<uint32_t>(c.x + kBlockCoordLimit);
  const uint64_t uy = static_cast<uint32_t>(c.y + kBlockCoordLimit);
  const uint64_t uz = static_cast<uint32_t>(c.z + kBlockCoordLimit);
  return (uz << 42) | (uy << 21) | ux;
}

inline BlockCoord unpack_block_key(uint64_t key) {
  return BlockCoord{static_cast<int32_t>(key & 0x1FFFFF) - kBlockCoordLimit,
                    static_cast<int32_t>((key >> 21) & 0x1FFFFF) - kBlockCoordLimit,
                    static_cast<int32_t>((key >> 42) & 0x1FFFFF) - kBlockCoordLimit};
}

// Host mirror of block_hash() in shaders/common/block_hash.glsl.
inline uint32_t block_hash(BlockCoord c) {
  uint32_t h = static_cast<uint32_t>(c.x) * 73856093u + static_cast<uint32_t>(c.y) * 19349669u +
               static_cast<uint32_t>(c.z) * 83492791u;
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

// One voxel as the host reads and writes it (SparseVolume::download_blocks,
// write_blocks); on the device the TSDF and weight share a sample word.
struct HostVoxel {
  float tsdf = 0.0f;
  float weight = 0.0f;
  uint32_t rgba = 0;
};

struct HashEntry {
  uint64_t key;
  uint32_t slot;
  uint32_t stamp;
};
static_assert(sizeof(HashEntry) == 16);

// Per-slot record: the block coordinate, whether the slot is in use, and the
// garbage collector's marks (which collection listed the block as changed,
// which found surface in it).
struct SlotRecord {
  int32_t x, y, z;
  uint32_t live;
  uint32_t candidate_epoch;
  uint32_t surface_epoch;
  uint32_t generation;  // unique per slot assignment (MapCounters::assignments); 0 = never assigned
  uint32_t pad1;
};
static_assert(sizeof(SlotRecord) == 32);

struct MapCounters {
  int32_t free_count;        // slots on the free list; persists
  uint32_t new_count;        // entries inserted by this submission
  uint32_t touched_count;    // entries touched by this submission's rays
  uint32_t probe_overflows;  // inserts that ran out of probes
  uint32_t out_of_range;     // blocks beyond the packable coordinates
  uint32_t freed_count;      // blocks freed by garbage collection
  uint32_t ray_overflows;    // rays that crossed more blocks than one walk takes
  uint32_t assigned_count;   // new entries that got a slot in this submission
  int32_t free_before;       // free_count when that assignment began
  uint32_t gc_candidates;    // slots changed since the last collection; persists
  uint32_t assign_args[3];   // indirect dispatch arguments
  uint32_t integrate_args[3];
  uint32_t collect_args[3];   // one workgroup per collection candidate
  uint32_t release_args[3];   // one invocation per collection candidate
  uint32_t assignments;       // slot assignments ever made; persists (the last generation handed out)
};
static_assert(sizeof(MapCounters) == 92);

}  // namespace semfuse::engine
