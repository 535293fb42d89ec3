#pragma once
// The CPU twins' picture of the engine's sparse TSDF volume (engine/map/
// sparse_volume.h): 8x8x8-voxel blocks keyed by the engine's block
// coordinates, kept in a std::map ordered by (z, y, x), the same order the
// GPU mesher walks blocks in. Plain and slow on purpose: it is what the GPU
// stages are checked against.

#include <array>
#include <cstdint>
#include <map>
#include <tuple>

#include "engine/map/map_types.h"

namespace semfuse::reference {

// engine::kBlockSide as an int: global voxel coordinates are negative below
// the origin, and the twins do their block arithmetic on them in int.
inline constexpr int kSignedBlockSide = static_cast<int>(engine::kBlockSide);

struct Voxel {
  float tsdf = 0.0f;    // signed distance / truncation, in [-1, 1]
  float weight = 0.0f;  // 0: never observed
  std::array<uint8_t, 3> color{0, 0, 0};
};

// z, then y, then x: the order of blocks in an extracted mesh.
struct BlockCoordLess {
  bool operator()(const engine::BlockCoord& a, const engine::BlockCoord& b) const {
    return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x);
  }
};

using Block = std::array<Voxel, engine::kBlockVoxels>;

inline int local_index(int x, int y, int z) { return x + kSignedBlockSide * (y + kSignedBlockSide * z); }

inline int floor_div(int a, int b) { return (a >= 0) ? a / b : -((-a + b - 1) / b); }

struct BlockMap {
  float voxel_size = 0.02f;
  std::map<engine::BlockCoord, Block, BlockCoordLess> blocks;

  // The voxel at global voxel coordinates (block * 8 + local), or nullptr
  // when its block is not allocated.
  const Voxel* voxel(int gx, int gy, int gz) const {
    const engine::BlockCoord b{floor_div(gx, kSignedBlockSide), floor_div(gy, kSignedBlockSide),
                               floor_div(gz, kSignedBlockSide)};
    auto it = blocks.find(b);
    if (it == blocks.end()) return nullptr;
    return &it->second[local_index(gx - b.x * kSignedBlockSide, gy - b.y * kSignedBlockSide,
                                   gz - b.z * kSignedBlockSide)];
  }
};

}  // namespace semfuse::reference
