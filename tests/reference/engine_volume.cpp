#include "tests/reference/engine_volume.h"

namespace semfuse::reference {

BlockMap from_engine_blocks(const std::vector<engine::DownloadedBlock>& blocks, float voxel_size) {
  BlockMap out;
  out.voxel_size = voxel_size;
  for (const auto& b : blocks) {
    Block& block = out.blocks[b.coord];
    for (uint32_t i = 0; i < engine::kBlockVoxels; ++i) {
      const engine::HostVoxel& g = b.voxels[i];
      block[i].tsdf = g.tsdf;
      block[i].weight = g.weight;
      block[i].color = {uint8_t(g.rgba & 0xFF), uint8_t((g.rgba >> 8) & 0xFF), uint8_t((g.rgba >> 16) & 0xFF)};
    }
  }
  return out;
}

std::vector<engine::DownloadedBlock> to_engine_blocks(const BlockMap& volume) {
  std::vector<engine::DownloadedBlock> out;
  for (const auto& [coord, block] : volume.blocks) {
    engine::DownloadedBlock b;
    b.coord = coord;
    b.voxels.resize(engine::kBlockVoxels);
    for (uint32_t i = 0; i < engine::kBlockVoxels; ++i) {
      const Voxel& v = block[i];
      b.voxels[i] = {v.tsdf, v.weight, uint32_t(v.color[0]) | (uint32_t(v.color[1]) << 8) | (uint32_t(v.color[2]) << 16)};
    }
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace semfuse::reference
