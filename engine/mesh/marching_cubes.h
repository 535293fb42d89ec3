#pragma once
// Marching cubes over a whole SparseVolume on the GPU, across block borders:
// one vertex per crossed voxel edge, shared by every triangle that uses it,
// so the mesh is indexed, has no duplicate vertices and no cracks at block
// seams. Blocks are meshed in (z, y, x) order and voxels in local order, so
// the same volume always gives the same vertex and triangle order.
//
// Passes (shaders/mesh): link_neighbors (each block's 26 neighbours through
// the hash table), classify (cube completeness and corner signs per voxel),
// count (vertices and triangles per voxel, prefix sums per block), then a host
// scan over blocks, then emit, in chunks of blocks whose output fits a bounded
// buffer, each read back before the next.

#include <cstdint>
#include <vector>

#include "engine/map/sparse_volume.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/vk/commands.h"
#include "engine/vk/pipeline.h"

namespace semfuse::engine {

struct MeshExtractionStats {
  uint32_t blocks = 0;
  uint64_t vertices = 0;
  uint64_t triangles = 0;
  uint32_t chunks = 0;
  double host_ms = 0.0;
  std::vector<vk::StageTime> gpu_stages;
};

class MarchingCubes {
 public:
  // `max_chunk_bytes` bounds each output buffer of one emit chunk.
  MarchingCubes(vk::Context& context, const SparseVolume& volume, uint64_t max_chunk_bytes = 64ull << 20);

  TriangleMesh extract(MeshExtractionStats* stats = nullptr);

 private:
  vk::Context& context_;
  const SparseVolume& volume_;
  uint64_t max_chunk_bytes_;
  uint32_t scratch_blocks_per_page_;
  vk::ComputePipeline link_;
  vk::ComputePipeline classify_;
  vk::ComputePipeline count_;
  vk::ComputePipeline emit_;
  vk::Buffer mc_table_;
};

}  // namespace semfuse::engine
