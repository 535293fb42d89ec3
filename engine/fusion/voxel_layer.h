#pragma once
// Per-voxel state beside the TSDF, in layers: seed 002's class confidences
// (SemanticFusion) today; instance-label counts, segment ids and a datacost
// are meant to join the same way. A layer owns its state (a BlockPool
// indexed by the block's slot, grown with the volume and counted against
// its memory budget), its pipelines, its own passes and its CPU twin; the
// TsdfIntegrator drives every layer attached to it through this interface
// and the MarchingCubes mesher asks each for its per-vertex attributes, so a
// new layer needs no edit of either.
//
// What a layer gets from the integration pass: the one projection of each
// voxel that serves the TSDF also lists, per frame, every quad of 4 voxels
// along x that lies within the band of its pixels' depth and so changes
// some layer's state, with those pixels (LayerWork, engine/fusion/
// layer_work.h; shaders/common/layer_work.glsl). Each layer updates the
// listed quads in its own pass (SemanticFusion: fusion/update_semantics),
// one invocation a quad. A quad whose x-row held the state of an earlier
// block in the slot is listed as stale: the layer starts it from zero.

#include <cstdint>
#include <string>

#include "engine/fusion/fusion_types.h"
#include "engine/map/sparse_volume.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"
#include "engine/vk/pass.h"

namespace semfuse::engine {

// What a layer's update pass binds from the integrator for one frame's
// listed quads: LayerWork (the list; its header holds the update's
// indirect arguments, 64 quads a workgroup, at `update_args_offset`),
// LayerRows (the row generations), Slots and MapCounters.
struct LayerUpdate {
  vk::PassResources resources;
  const vk::Buffer* work = nullptr;
  VkDeviceSize update_args_offset = 0;
};

// What a layer's per-vertex pass binds for one emit chunk of the mesher:
// VertexEdges (per vertex: both voxels' slots, their local indices packed
// as a | b << 16, and t as float bits), LayerRows and Slots; and the chunk's
// first vertex in the whole mesh and its vertex count.
struct LayerVertices {
  vk::PassResources resources;
  uint64_t first_vertex = 0;
  uint32_t vertex_count = 0;
};

class VoxelLayer {
 public:
  virtual ~VoxelLayer() = default;

  // Names the layer's stage in timings ("semantics").
  virtual std::string name() const = 0;
  // The volume whose slots index the layer's state.
  virtual const SparseVolume& volume() const = 0;
  // Device bytes of one block's state.
  virtual uint32_t bytes_per_block() const = 0;
  // Half-width, in voxels, of the band around each pixel's surface whose
  // voxels the pixel's input reaches, cut at the truncation band; 0: the
  // truncation band itself. Every layer of an integrator agrees on it.
  virtual float band_voxels() const { return 0.0f; }

  // Before each frame, device idle: grows the state to `blocks` slots (the
  // block pool's capacity) and rebuilds what depends on its page count.
  virtual void ensure_capacity(uint32_t blocks) = 0;
  // Throws std::invalid_argument when the input staged for the next frame
  // does not fit `frame` (another size, or none).
  virtual void check_frame(const FusionFrame& frame) const = 0;
  // Records the move of the staged input to the device, before the
  // integration pass.
  virtual void record_upload(vk::CommandRecorder& rec) const = 0;
  // Records the update of the listed quads, after the integration pass.
  virtual void record_update(vk::CommandRecorder& rec, const LayerUpdate& update) = 0;

  // Meshing: sizes the layer's per-vertex outputs in `mesh` for `vertices`
  // vertices and its chunk buffers for `chunk_vertices` at most; records
  // one chunk's attributes after emission; and, after that submission,
  // copies them into `mesh`. A layer without vertex attributes keeps the
  // defaults.
  virtual void begin_mesh(TriangleMesh& /*mesh*/, uint64_t /*vertices*/, uint64_t /*chunk_vertices*/) {}
  virtual void record_vertices(vk::CommandRecorder& /*rec*/, const LayerVertices& /*chunk*/) {}
  virtual void read_vertices(TriangleMesh& /*mesh*/, const LayerVertices& /*chunk*/) const {}
  // Bytes a vertex of the layer's chunk outputs take (the mesher bounds its
  // chunks by the largest output a vertex has).
  virtual uint32_t bytes_per_vertex() const { return 0; }
};

}  // namespace semfuse::engine
