#pragma once
// Marching cubes over a whole SparseVolume on the GPU, across block borders:
// one vertex per crossed voxel edge, shared by every triangle that uses it,
// so the mesh is indexed, has no duplicate vertices and no cracks at block
// seams. Blocks are meshed in (z, y, x) order and voxels in local order, so
// the same volume always gives the same vertex and triangle order.
//
// Passes (shaders/mesh): the host lists the blocks in mesh order and links
// each to its 26 neighbours; then occupancy (per row: observed and inside
// voxels, and the TSDF samples unless the list is too long for them), cubes (per row: complete cubes, crossing
// edges, configurations, triangle counts) and vertices (per row: edges that
// carry a vertex; per block: prefix sums and totals) in one submission; the
// host scans over blocks and splits the output into chunks that fit a bounded
// buffer; then per chunk emit (per row: list the vertices, write the
// triangles) and emit_vertices (per vertex: position, normal, colour), read
// back before the next chunk. Scratch buffers are kept between calls and
// grow when a volume needs more. Voxel layers (engine/fusion/voxel_layer.h)
// add their per-vertex attributes: after emit_vertices writes each vertex's
// edge, each layer's own pass interpolates its state along it.

#include <cstdint>
#include <memory>
#include <vector>

#include "engine/fusion/voxel_layer.h"
#include "engine/map/sparse_volume.h"
#include "engine/mesh/mesh_passes.h"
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
  // `max_chunk_bytes` bounds each output buffer of one emit chunk;
  // `max_samples_bytes` (0: the device's binding limit) bounds the TSDF
  // samples array, past which the passes read the pool instead;
  // `max_array_bytes` (0: the binding limit) the other per-block arrays,
  // past which the passes reach them by device address. Tests set both low
  // to run those paths on small volumes.
  MarchingCubes(vk::Context& context, const SparseVolume& volume, uint64_t max_chunk_bytes = 64ull << 20,
                uint64_t max_samples_bytes = 0, uint64_t max_array_bytes = 0);

  TriangleMesh extract(MeshExtractionStats* stats = nullptr) { return extract({}, stats); }
  // The same mesh with each layer's per-vertex attributes (SemanticFusion:
  // the class confidences and mean reliability, TriangleMesh::class_count,
  // class_confidences, reliability).
  TriangleMesh extract(const std::vector<VoxelLayer*>& layers, MeshExtractionStats* stats = nullptr);
  // Whether extraction measures its GPU stages (MeshExtractionStats::
  // gpu_stages; default no): each timestamp waits for the work before it,
  // which on lavapipe cost a small volume's extraction a quarter of its time.
  void set_timing(bool on) { timing_ = on; }

 private:
  vk::Context& context_;
  const SparseVolume& volume_;
  uint64_t max_chunk_bytes_;
  uint64_t max_samples_bytes_;
  uint64_t max_array_bytes_;
  // The passes, for the voxel pool's access and the samples choice.
  void build_voxel_pipelines(bool samples_in_pool, bool arrays_by_address);
  // The push constants of a dispatch: the range, and the arrays' addresses.
  mesh_passes::MeshPush push(uint32_t first, uint32_t count, uint32_t empty_block, uint32_t vertex_base,
                             uint32_t triangle_base) const;
  // Runs every pass once over nothing (see the definition).
  void warm_up();
  // The buffers the passes bind, by name.
  vk::PassResources resources() const;
  // `buffer` with at least `bytes`, reallocated (with headroom) when smaller.
  vk::Buffer& scratch(vk::Buffer& buffer, uint64_t bytes, vk::MemoryUse use, const char* name);

  PoolAccess pipelines_access_ = PoolAccess::Bound;
  bool pipelines_samples_in_pool_ = false;
  bool pipelines_arrays_by_address_ = false;
  vk::ComputePipeline occupancy_;
  vk::ComputePipeline cubes_;
  vk::ComputePipeline vertices_;
  vk::ComputePipeline emit_;
  vk::ComputePipeline emit_vertices_;
  vk::ComputePipeline emit_vertices_edges_;  // emit_vertices, also writing each vertex's edge
  vk::Buffer mc_table_;
  std::unique_ptr<vk::CommandRecorder> recorder_;
  bool timing_ = false;

  // Per-block scratch (shaders/common/mesh_volume.glsl), kept between calls.
  vk::Buffer mesh_blocks_, neighbors_, occupancy_rows_, samples_, cube_masks_, cube_configs_, vertex_rows_;
  vk::Buffer block_offsets_, block_totals_, emit_blocks_;
  // Per-chunk outputs.
  vk::Buffer vertex_list_, vertices_out_, normals_out_, triangles_out_;
  vk::Buffer vertex_edges_;
};

}  // namespace semfuse::engine
