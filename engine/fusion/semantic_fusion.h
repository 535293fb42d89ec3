#pragma once
// Semantic fusion into a SparseVolume (seed 002, eq. 1-4), a voxel layer
// (engine/fusion/voxel_layer.h): each voxel keeps a confidence per class of
// the run's class set, fused as a running average weighted by each pixel's
// reliability W_F = W^D(depth) * W^B, where W^B (the depth-edge term)
// applies only to the layout classes (wall, floor). So a voxel needs its C
// confidences and just two weights, W for the layout classes and W for the
// others, plus its observation count (for the mean reliability the CRF
// uses).
//
// State lives in a BlockPool indexed by block slot: 16-bit fixed-point
// confidences (steps of 1.5e-5) and three floats, 12 + 4 * ceil(C / 2)
// bytes per voxel (52 for 20 classes), plus the voxel layers' row
// generations (half a byte a voxel, SparseVolume::layer_rows); bytes_per_voxel()
// gives the exact figure with them. Inputs arrive quantised: the
// confidences to 8 bits, the two pixel weights to 16 bits
// (quantize_semantic_pixels, which the CPU reference shares).
//
// The update runs with the TSDF integration of each frame: stage() the
// frame's semantics first, then TsdfIntegrator::integrate the frame. The
// integration pass lists the quads of 4 voxels whose layer state the frame
// changes, and fusion/update_semantics updates those
// (common/semantic_update.glsl).

#include <array>
#include <cstdint>
#include <vector>

#include "engine/fusion/fusion_types.h"
#include "engine/fusion/voxel_layer.h"
#include "engine/map/block_pool.h"
#include "engine/map/sparse_volume.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/staged_buffer.h"

namespace semfuse::engine {

constexpr uint32_t kMaxSemanticClasses = 64;

struct SemanticParams {
  uint32_t class_count = 20;
  // Positions of wall and floor (the layout classes) in the class set, -1
  // where absent: their confidences take the boundary-weighted reliability.
  int32_t wall_class = -1;
  int32_t floor_class = -1;
  // Half-width of the band around each pixel's surface whose voxels take
  // the pixel's confidences, in voxels, cut at the truncation band; 0: the
  // truncation band itself, as the TSDF update (seed 002: the semantic
  // update "follows a similar way to the original TSDF update"). A narrower
  // band is cheaper and keeps labels to the voxels at the surface, but
  // scores lower (docs/benchmarks.md).
  float band_voxels = 0.0f;
  // Blocks of class state per page; 0: as many as one page holds (40,329 at
  // 20 classes, BlockPool); and the largest page shaders reach through its
  // bindings, 0: one storage binding (5,041 blocks at 20 classes on
  // lavapipe). Smaller only to test the pages and the accesses.
  uint32_t blocks_per_page = 0;
  uint64_t max_bound_page_bytes = 0;
  void validate() const;
};

// One frame's semantic input at depth resolution, pixel-major.
struct SemanticFrame {
  uint32_t width = 0, height = 0;
  const float* confidences = nullptr;     // width * height * class_count, each in [0, 1]
  const float* depth_weight = nullptr;    // W^D per pixel, [0, 1]
  const float* boundary_weight = nullptr; // W^B per pixel, [0, 1]; nullptr: 1 everywhere
};

// The quantised pixel records the GPU reads (shaders/common/semantic_update.glsl).
std::vector<uint32_t> quantize_semantic_pixels(const SemanticFrame& frame, uint32_t class_count);
// The same into `out`, width * height * semantic_pixel_words(class_count) words.
void quantize_semantic_pixels(const SemanticFrame& frame, uint32_t class_count, uint32_t* out);
size_t semantic_pixel_words(uint32_t class_count);
// What a record holds, as the GPU will read it: the dequantised confidences
// of pixel p, W^D and W^D * W^B.
struct SemanticPixel {
  bool informative = true;  // false: all confidences zero; the pixel changes nothing
  std::vector<float> confidences;
  float other_weight = 0, layout_weight = 0;
};
SemanticPixel dequantize_semantic_pixel(const std::vector<uint32_t>& records, uint32_t class_count, size_t pixel);

// A block's semantic state on the host (tests, exporters).
struct SemanticBlock {
  BlockCoord coord;
  std::vector<float> confidences;   // kBlockVoxels * class_count, voxel-major
  std::vector<float> other_weight;  // kBlockVoxels
  std::vector<float> layout_weight;
  std::vector<float> observations;
};

class SemanticFusion : public VoxelLayer {
 public:
  // Attaches its per-block state to `volume`'s memory budget
  // (SparseVolume::attach_block_state), with the layers' row generations,
  // so a run stays within --max-memory with its semantics.
  SemanticFusion(vk::Context& context, SparseVolume& volume, const SemanticParams& params);
  // Device bytes of one block's class state for `params`' class count (the
  // row generations not included: kLayerRowBytes more).
  static uint32_t block_bytes_for(const SemanticParams& params);

  // Makes `frame` the semantics the next TsdfIntegrator::integrate fuses
  // (quantised straight into the staging memory).
  void stage(const SemanticFrame& frame);
  // The same for pixel records packed beforehand by quantize_semantic_pixels
  // (width * height * semantic_pixel_words(class count) words), so the
  // packing can run on another thread, ahead of the fusion.
  void stage_packed(const uint32_t* records, uint32_t width, uint32_t height);
  uint32_t staged_width() const { return staged_width_; }
  uint32_t staged_height() const { return staged_height_; }

  const SemanticParams& params() const { return params_; }
  // Bytes a voxel of class state takes with its share of the row generations.
  double bytes_per_voxel() const { return static_cast<double>(block_bytes_ + kLayerRowBytes) / kBlockVoxels; }
  uint32_t page_count() const { return state_.page_count(); }
  PoolAccess access() const { return state_.access(); }

  // Every live block's state (rows whose state is stale read as zero).
  std::vector<SemanticBlock> download_blocks() const;

  // VoxelLayer
  std::string name() const override { return "semantics"; }
  const SparseVolume& volume() const override { return volume_; }
  uint32_t bytes_per_block() const override { return block_bytes_; }
  float band_voxels() const override { return params_.band_voxels; }
  void ensure_capacity(uint32_t blocks) override;
  void check_frame(const FusionFrame& frame) const override;
  // Moves the staged records to the device (a copy from the staging twin
  // where device memory is not host-visible, a flush where it is not
  // coherent).
  void record_upload(vk::CommandRecorder& rec) const override;
  void record_update(vk::CommandRecorder& rec, const LayerUpdate& update) override;
  // Each vertex's class confidences and mean reliability, interpolated
  // along its edge (TriangleMesh::class_count, class_confidences,
  // reliability), in the pass mesh/semantic_vertices.
  void begin_mesh(TriangleMesh& mesh, uint64_t vertices, uint64_t chunk_vertices) override;
  void record_vertices(vk::CommandRecorder& rec, const LayerVertices& chunk) override;
  void read_vertices(TriangleMesh& mesh, const LayerVertices& chunk) const override;
  uint32_t bytes_per_vertex() const override { return params_.class_count * sizeof(float); }

 private:
  // The staging memory for `bytes` of pixel records.
  uint32_t* pixel_memory(VkDeviceSize bytes);
  // The constants of common/semantic_pool.glsl (3..5), and with those of
  // common/semantic_update.glsl (6, 7).
  std::vector<vk::SpecializationConstant> pool_constants() const;
  vk::PassResources own_resources() const;

  vk::Context& context_;
  SparseVolume& volume_;
  SemanticParams params_;
  uint32_t block_bytes_ = 0;
  BlockPool state_;
  PoolAccess pipelines_access_ = PoolAccess::Bound;
  PoolAccess pipelines_rows_ = PoolAccess::Bound;
  vk::ComputePipeline update_;
  vk::ComputePipeline vertices_;
  vk::StagedBuffer pixels_;
  vk::TexelView pixel_texels_;  // pixels_ as uvec2 texels: lavapipe fetches texels faster than it gathers
  uint32_t staged_width_ = 0, staged_height_ = 0;
  // Per-chunk outputs of the mesher's vertex pass.
  vk::Buffer confidences_out_, reliability_out_;
};

}  // namespace semfuse::engine
