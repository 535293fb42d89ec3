#pragma once
// Marching cubes over a whole SparseVolume on the GPU, across block borders:
// one vertex per crossed voxel edge, shared by every triangle that uses it,
// so the mesh is indexed, has no duplicate vertices and no cracks at block
// seams. Blocks are meshed in (z, y, x) order and voxels in local order, so
// the same volume always gives the same vertex and triangle order.
//
// Passes (shaders/mesh), one invocation per x-row of 8 voxels, speaking in
// 8-bit row masks: link_neighbors (each block's 26 neighbours through the
// hash table), occupancy (observed and inside voxels), cubes (complete cubes,
// crossing edges), vertices (edges that carry a vertex; counts per row),
// prefix (per-block sums of the rows), then the host's scan over blocks,
// then emit, in chunks of blocks whose output fits a bounded buffer, each read
// back before the next.

#include <cstdint>
#include <vector>

#include "engine/fusion/semantic_fusion.h"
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
  // The same mesh with each vertex's class confidences and mean
  // reliability interpolated from `semantics` (TriangleMesh::class_count,
  // class_confidences, reliability), in the pass mesh/semantic_vertices.
  TriangleMesh extract(const SemanticFusion& semantics, MeshExtractionStats* stats = nullptr);

 private:
  TriangleMesh extract_mesh(const SemanticFusion* semantics, MeshExtractionStats* stats);

  vk::Context& context_;
  const SparseVolume& volume_;
  uint64_t max_chunk_bytes_;
  void build_voxel_pipelines();

  uint32_t pipelines_page_count_ = 0;
  vk::ComputePipeline link_;
  vk::ComputePipeline occupancy_;
  vk::ComputePipeline cubes_;
  vk::ComputePipeline vertices_;
  vk::ComputePipeline prefix_;
  vk::ComputePipeline emit_;
  vk::ComputePipeline emit_edges_;  // emit, also writing each vertex's edge
  vk::ComputePipeline semantic_vertices_;
  uint32_t semantic_pipeline_pages_ = 0;
  vk::Buffer mc_table_;
  vk::Buffer placeholder_;  // bound where a pass does not use a binding
};

}  // namespace semfuse::engine
