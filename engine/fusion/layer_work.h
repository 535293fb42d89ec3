#pragma once
// What the TSDF integration pass hands the voxel layers (engine/fusion/
// voxel_layer.h) each frame: the work list, every quad of 4 voxels along x
// whose layer state the frame changes, with the four voxels' pixels
// (shaders/common/layer_work.glsl), and in its header the indirect
// arguments of the passes around it. The listing pass also settles the
// rows' generations (SparseVolume::layer_rows), so every layer sees the
// same rows as stale and no layer pass touches a quad it was not given.
// The list is sized for the blocks a frame touches (128 quads each) and
// grows ahead of need, as the hash table does; a frame that touches more
// blocks than it holds is integrated first and listed in a second
// submission once the list has grown (TsdfIntegrator).

#include <cstdint>

#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"
#include "engine/vk/host_readback.h"

namespace semfuse::engine {

// Host mirror of the list's header (shaders/common/layer_work.glsl); the
// listed quads, a uvec4 each, follow it.
struct LayerWorkHeader {
  uint32_t item_count = 0;    // quads listed this frame
  uint32_t lost_items = 0;    // quads that found the list full: a bug, the list is sized for the frame
  uint32_t deferred = 0;      // 1: the frame touched more blocks than the list holds; nothing was listed
  uint32_t pad0 = 0;
  uint32_t list_args[3] = {};      // the integration pass that lists quads
  uint32_t geometry_args[3] = {};  // the one that does not (a deferred frame's)
  uint32_t update_args[3] = {};    // the layers' update passes, 64 quads a workgroup
  uint32_t pad1[3] = {};
};
static_assert(sizeof(LayerWorkHeader) == 64);

// Quads a block has, and so at most lists per frame.
inline constexpr uint32_t kLayerQuadsPerBlock = 128;

class LayerWork {
 public:
  explicit LayerWork(vk::Context& context);

  // Sizes the list for frames touching up to `blocks` blocks, within what
  // one binding holds (device idle).
  void reserve(uint32_t blocks);
  uint32_t capacity_blocks() const { return capacity_blocks_; }

  const vk::Buffer& list() const { return list_; }

  // Copies the header for header() after the submission.
  void record_header_readback(vk::CommandRecorder& rec) const { readback_.record(rec, list_); }
  // The last submission's header; throws when quads were lost (a bug).
  LayerWorkHeader header() const;

 private:
  vk::Context& context_;
  vk::Buffer list_;
  vk::HostReadback<LayerWorkHeader> readback_;
  uint32_t capacity_blocks_ = 0;
};

}  // namespace semfuse::engine
