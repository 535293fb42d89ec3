#pragma once
// Conversions between the engine's downloaded blocks and the reference's
// BlockMap, so tests can feed one picture to both sides.

#include <vector>

#include "engine/map/sparse_volume.h"
#include "tests/reference/block_map.h"

namespace semfuse::reference {

BlockMap from_engine_blocks(const std::vector<engine::DownloadedBlock>& blocks, float voxel_size);
std::vector<engine::DownloadedBlock> to_engine_blocks(const BlockMap& volume);

}  // namespace semfuse::reference
