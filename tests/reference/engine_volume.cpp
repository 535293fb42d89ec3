#include "tests/reference/engine_volume.h"

namespace semfuse::reference {

SparseVolume from_engine_blocks(const std::vector<engine::DownloadedBlock>& blocks, float voxel_size) {
  SparseVolume out;
  out.voxel_size = voxel_size;
  for (const auto& b : blocks) {
    Block& block = out.blocks[{b.coord.x, b.coord.y, b.coord.z}];
    for (int i = 0; i < kBlockVoxels; ++i) {
      const engine::HostVoxel& g = b.voxels[i];
      block[i].tsdf = g.tsdf;
      block[i].weight = g.weight;
      block[i].color = {uint8_t(g.rgba & 0xFF), uint8_t((g.rgba >> 8) & 0xFF), uint8_t((g.rgba >> 16) & 0xFF)};
    }
  }
  return out;
}

std::vector<engine::DownloadedBlock> to_engine_blocks(const SparseVolume& volume) {
  std::vector<engine::DownloadedBlock> out;
  for (const auto& [coord, block] : volume.blocks) {
    engine::DownloadedBlock b;
    b.coord = {coord.x, coord.y, coord.z};
    b.voxels.resize(kBlockVoxels);
    for (int i = 0; i < kBlockVoxels; ++i) {
      const Voxel& v = block[i];
      b.voxels[i] = {v.tsdf, v.weight, uint32_t(v.color[0]) | (uint32_t(v.color[1]) << 8) | (uint32_t(v.color[2]) << 16)};
    }
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace semfuse::reference
