#pragma once
// Semantic fusion into a SparseVolume (seed 002, eq. 1-4): each voxel keeps
// a confidence per class of the run's class set, fused as a running average
// weighted by each pixel's reliability W_F = W^D(depth) * W^B, where W^B (the
// depth-edge term) applies only to the layout classes (wall, floor). So a
// voxel needs its C confidences and just two weights, W for the layout
// classes and W for the others, plus its observation count (for the mean
// reliability the CRF uses).
//
// State lives beside the voxel pool, in its own pages indexed by block
// slot: 16-bit fixed-point confidences (steps of 1.5e-5) and three floats,
// 12 + 4 * ceil(C / 2) bytes per voxel (52 for 20 classes) plus the slot
// generation of each 8-voxel row (half a byte a voxel); bytes_per_voxel()
// gives the exact figure. Inputs arrive quantised: the
// confidences to 8 bits, the two pixel weights to 16 bits
// (quantize_semantic_pixels, which the CPU reference shares).
//
// The update runs with the TSDF integration of each frame
// (TsdfIntegrator::integrate(frame, semantics)): stage() the frame's
// semantics first, then integrate the frame. The integration pass lists the
// quads of 4 voxels whose class state the frame changes, and a second pass
// updates just those (shaders/common/semantic_work.glsl,
// fusion/update_semantics.comp, common/semantic_update.glsl); a frame
// touching more blocks than the list holds is updated inside the
// integration pass instead, with the same result.

#include <array>
#include <cstdint>
#include <vector>

#include "engine/fusion/fusion_types.h"
#include "engine/map/sparse_volume.h"
#include "engine/vk/host_readback.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/staged_buffer.h"

namespace semfuse::engine {

constexpr uint32_t kMaxSemanticClasses = 64;
constexpr uint32_t kMaxSemanticPages = 8;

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
  // Blocks of class state per page; 0: as many as one buffer binding holds
  // (4,993 at 20 classes on lavapipe). Smaller only to test the pages.
  uint32_t blocks_per_page = 0;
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

// The header of the per-frame work list (shaders/common/semantic_work.glsl);
// the listed quads follow it.
struct SemanticWorkHeader {
  uint32_t item_count = 0;
  uint32_t lost_items = 0;
  uint32_t pad0 = 0, pad1 = 0;
  uint32_t list_args[3] = {};
  uint32_t inplace_args[3] = {};
  uint32_t update_args[3] = {};
  uint32_t pad2[3] = {};
};
static_assert(sizeof(SemanticWorkHeader) == 64);

// A block's semantic state on the host (tests, exporters).
struct SemanticBlock {
  BlockCoord coord;
  std::vector<float> confidences;   // kBlockVoxels * class_count, voxel-major
  std::vector<float> other_weight;  // kBlockVoxels
  std::vector<float> layout_weight;
  std::vector<float> observations;
};

class SemanticFusion {
 public:
  // Attaches its per-block state to `volume`'s memory budget
  // (SparseVolume::attach_block_state), so a run stays within --max-memory
  // with its semantics.
  SemanticFusion(vk::Context& context, SparseVolume& volume, const SemanticParams& params);
  // Device bytes of one block's semantic state for `params`' class count.
  static uint32_t block_bytes_for(const SemanticParams& params);

  // Makes `frame` the semantics the next TsdfIntegrator::integrate(frame,
  // *this) fuses (quantised straight into the staging memory).
  void stage(const SemanticFrame& frame);
  // The same for pixel records packed beforehand by quantize_semantic_pixels
  // (width * height * semantic_pixel_words(class count) words), so the
  // packing can run on another thread, ahead of the fusion.
  void stage_packed(const uint32_t* records, uint32_t width, uint32_t height);
  // Records the staged records' move to the device (a copy from the
  // staging twin where device memory is not host-visible, a flush where it
  // is not coherent); the integrator calls it before its passes.
  void record_upload(vk::CommandRecorder& rec) const;
  uint32_t staged_width() const { return staged_width_; }
  uint32_t staged_height() const { return staged_height_; }

  const SemanticParams& params() const { return params_; }
  SparseVolume& volume() const { return volume_; }
  uint32_t bytes_per_block() const { return block_bytes_; }
  double bytes_per_voxel() const { return static_cast<double>(block_bytes_) / kBlockVoxels; }
  uint32_t page_count() const { return static_cast<uint32_t>(pages_.size()); }
  const std::array<vk::BufferRange, kMaxSemanticPages>& page_ranges() const { return page_ranges_; }
  // The same pages as uvec4 texels, which the update reads its old state from.
  const std::array<vk::BufferRange, kMaxSemanticPages>& page_texel_ranges() const { return page_texel_ranges_; }
  // Specialisation constants 3..5 of shaders/common/semantic_pool.glsl.
  std::vector<vk::SpecializationConstant> pool_constants() const;

  // For the integration pass (TsdfIntegrator): grows the pages to the block
  // pool's capacity; the constants of shaders/common/semantic_update.glsl
  // (3..7); the staged pixel records; the band's half-width in metres.
  void ensure_capacity();
  std::vector<vk::SpecializationConstant> integration_constants() const;
  // The staged records as R32G32_UINT texels (the update fetches them).
  vk::BufferRange staged_pixels() const { return pixel_texels_.binding(); }
  float band_metres(const TsdfParams& tsdf) const;

  // The per-frame work list, sized for `blocks` touched blocks a frame (128
  // quads each), within what one binding holds. The integrator reserves ahead, as for the hash
  // table; a frame that touches more blocks fuses its semantics in place.
  void reserve_work(uint32_t blocks);
  uint32_t work_capacity_blocks() const { return work_blocks_; }
  const vk::Buffer& work() const { return work_; }
  // Copies the list's header for work_header() after the submission.
  void record_work_readback(vk::CommandRecorder& rec) const;
  // The header of the last frame's list (quads listed, none lost: a lost
  // quad is a bug and throws).
  SemanticWorkHeader work_header() const;

  // Every live block's state (blocks whose state is stale read as zero).
  std::vector<SemanticBlock> download_blocks() const;

 private:
  // The staging memory for `bytes` of pixel records.
  uint32_t* pixel_memory(VkDeviceSize bytes);

  vk::Context& context_;
  SparseVolume& volume_;
  SemanticParams params_;
  uint32_t block_bytes_ = 0;
  uint32_t blocks_per_page_ = 0;
  uint32_t capacity_ = 0;  // blocks the pages hold
  std::vector<vk::Buffer> pages_;
  std::array<vk::BufferRange, kMaxSemanticPages> page_ranges_{};
  std::vector<vk::TexelView> page_texels_;
  std::array<vk::BufferRange, kMaxSemanticPages> page_texel_ranges_{};
  vk::StagedBuffer pixels_;
  vk::TexelView pixel_texels_;  // pixels_ as uvec2 texels: lavapipe fetches texels faster than it gathers
  uint32_t staged_width_ = 0, staged_height_ = 0;
  vk::Buffer work_;           // SemanticWorkHeader, then the listed quads
  vk::HostReadback<SemanticWorkHeader> work_readback_;  // the header, for the host
  uint32_t work_blocks_ = 0;  // touched blocks the list holds
};

}  // namespace semfuse::engine
