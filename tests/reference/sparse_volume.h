#pragma once
// The CPU reference's picture of semfuse's sparse TSDF volume: 8x8x8-voxel
// blocks keyed by integer block coordinates, kept in a std::map ordered by
// (z, y, x), the same order the GPU mesher walks blocks in. Plain and slow on
// purpose: it is what the GPU stages are checked against.

#include <array>
#include <cstdint>
#include <map>
#include <tuple>

namespace semfuse::reference {

constexpr int kBlockSide = 8;
constexpr int kBlockVoxels = kBlockSide * kBlockSide * kBlockSide;

struct Voxel {
  float tsdf = 0.0f;    // signed distance / truncation, in [-1, 1]
  float weight = 0.0f;  // 0: never observed
  std::array<uint8_t, 3> color{0, 0, 0};
};

struct BlockCoord {
  int32_t x = 0, y = 0, z = 0;
  friend bool operator==(const BlockCoord&, const BlockCoord&) = default;
};

// z, then y, then x: the order of blocks in an extracted mesh.
struct BlockCoordLess {
  bool operator()(const BlockCoord& a, const BlockCoord& b) const {
    return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x);
  }
};

using Block = std::array<Voxel, kBlockVoxels>;

inline int local_index(int x, int y, int z) { return x + kBlockSide * (y + kBlockSide * z); }

inline int floor_div(int a, int b) { return (a >= 0) ? a / b : -((-a + b - 1) / b); }

struct SparseVolume {
  float voxel_size = 0.02f;
  std::map<BlockCoord, Block, BlockCoordLess> blocks;

  // The voxel at global voxel coordinates (block * 8 + local), or nullptr
  // when its block is not allocated.
  const Voxel* voxel(int gx, int gy, int gz) const {
    const BlockCoord b{floor_div(gx, kBlockSide), floor_div(gy, kBlockSide), floor_div(gz, kBlockSide)};
    auto it = blocks.find(b);
    if (it == blocks.end()) return nullptr;
    return &it->second[local_index(gx - b.x * kBlockSide, gy - b.y * kBlockSide, gz - b.z * kBlockSide)];
  }
};

}  // namespace semfuse::reference
