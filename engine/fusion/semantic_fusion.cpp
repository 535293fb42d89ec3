#include "engine/fusion/semantic_fusion.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/fusion/semantic_passes.h"
#include "engine/vk/commands.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

// A block's layout (shaders/common/semantic_pool.glsl): each quad's fields
// side by side.
constexpr uint32_t kQuads = 128;
constexpr uint32_t kWOther = 0, kWLayout = 1, kCount = 2, kClasses = 3;
// Specialisation constants of common/layer_rows.glsl.
constexpr uint32_t kRowsBlocksPerPageConstant = 11, kRowsAccessConstant = 12;

uint32_t class_pairs(uint32_t classes) { return (classes + 1) / 2; }
// A record is whole two-word texels, padded with a zero word where needed:
// 6 words at 20 classes. (As 16-byte texels it was 8 words, two of them
// padding, and lavapipe gathers a texel's words one at a time.)
uint32_t pixel_words(uint32_t classes) { return (1 + (classes + 3) / 4 + 1) & ~1u; }

// Round to nearest (values are non-negative after the clamp); NaN maps to 0.
uint32_t unorm8(float v) { return static_cast<uint32_t>((v > 0.0f ? std::min(v, 1.0f) : 0.0f) * 255.0f + 0.5f); }
uint32_t unorm16(float v) { return static_cast<uint32_t>((v > 0.0f ? std::min(v, 1.0f) : 0.0f) * 65535.0f + 0.5f); }

// W^D * W^B <= W^D, so a record never holds W^D = 0 with W^D * W^B = 1.
constexpr uint32_t kNoInformation = 0xFFFF0000u;

}  // namespace

void SemanticParams::validate() const {
  if (class_count < 1 || class_count > kMaxSemanticClasses) {
    throw std::invalid_argument("semantic fusion: class count " + std::to_string(class_count) + " outside 1 .. " +
                                std::to_string(kMaxSemanticClasses));
  }
  if (!(band_voxels >= 0.0f) || band_voxels > 16.0f) {
    throw std::invalid_argument("semantic fusion: band of " + std::to_string(band_voxels) +
                                " voxels outside [0, 16]");
  }
  for (const int32_t c : {wall_class, floor_class}) {
    if (c < -1 || c >= static_cast<int32_t>(class_count)) {
      throw std::invalid_argument("semantic fusion: layout class " + std::to_string(c) + " outside the class set");
    }
  }
}

size_t semantic_pixel_words(uint32_t class_count) { return pixel_words(class_count); }

void quantize_semantic_pixels(const SemanticFrame& frame, uint32_t class_count, uint32_t* out) {
  if (frame.confidences == nullptr || frame.depth_weight == nullptr) {
    throw std::invalid_argument("semantic frame without confidences or depth weights");
  }
  // Class k is byte k % 4 of word 1 + k / 4, i.e. byte 4 + k of the record
  // in memory on a little-endian host; writing bytes lets the compiler
  // vectorise the loop.
  static_assert(std::endian::native == std::endian::little, "pixel records assume a little-endian host");
  const size_t pixels = static_cast<size_t>(frame.width) * frame.height;
  const uint32_t words = pixel_words(class_count);
  for (size_t p = 0; p < pixels; ++p) {
    uint32_t* record = out + p * words;
    for (uint32_t w = 1 + class_count / 4; w < words; ++w) record[w] = 0;  // padding bytes and words
    uint8_t* bytes = reinterpret_cast<uint8_t*>(record + 1);
    const float* c = frame.confidences + p * class_count;
    uint32_t any = 0;
    for (uint32_t k = 0; k < class_count; ++k) {
      const uint32_t q = unorm8(c[k]);
      bytes[k] = static_cast<uint8_t>(q);
      any |= q;
    }
    // A pixel without information (all confidences zero: unannotated, or
    // of a class outside the set) must not pull voxels towards zero.
    const float wd = frame.depth_weight[p];
    const float wb = frame.boundary_weight ? frame.boundary_weight[p] : 1.0f;
    record[0] = any ? unorm16(wd) | (unorm16(wd * wb) << 16) : kNoInformation;
  }
}

std::vector<uint32_t> quantize_semantic_pixels(const SemanticFrame& frame, uint32_t class_count) {
  std::vector<uint32_t> out(static_cast<size_t>(frame.width) * frame.height * pixel_words(class_count));
  quantize_semantic_pixels(frame, class_count, out.data());
  return out;
}

SemanticPixel dequantize_semantic_pixel(const std::vector<uint32_t>& records, uint32_t class_count, size_t pixel) {
  const uint32_t words = pixel_words(class_count);
  const uint32_t* record = &records.at(pixel * words);
  SemanticPixel out;
  out.informative = record[0] != kNoInformation;
  out.other_weight = static_cast<float>(record[0] & 0xFFFF) * (1.0f / 65535.0f);
  out.layout_weight = static_cast<float>(record[0] >> 16) * (1.0f / 65535.0f);
  out.confidences.resize(class_count);
  for (uint32_t k = 0; k < class_count; ++k) {
    out.confidences[k] = static_cast<float>((record[1 + k / 4] >> (8 * (k % 4))) & 0xFF) * (1.0f / 255.0f);
  }
  return out;
}

uint32_t SemanticFusion::block_bytes_for(const SemanticParams& params) {
  return kQuads * (kClasses + class_pairs(params.class_count)) * 16;
}

SemanticFusion::SemanticFusion(vk::Context& context, SparseVolume& volume, const SemanticParams& params)
    : context_(context), volume_(volume), params_(params) {
  params_.validate();
  block_bytes_ = block_bytes_for(params_);
  volume_.attach_layer_rows();
  volume_.attach_block_state(block_bytes_);
  state_ = BlockPool(context, "semantic", block_bytes_, params_.blocks_per_page, params_.max_bound_page_bytes);
  ensure_capacity(volume_.block_capacity());
}

std::vector<vk::SpecializationConstant> SemanticFusion::pool_constants() const {
  return {{3, params_.class_count}, {4, state_.blocks_per_page()}, {5, static_cast<uint32_t>(state_.access())},
          {6, params_.wall_class < 0 ? 0xFFFFFFFFu : uint32_t(params_.wall_class)},
          {7, params_.floor_class < 0 ? 0xFFFFFFFFu : uint32_t(params_.floor_class)}};
}

void SemanticFusion::ensure_capacity(uint32_t blocks) {
  state_.grow(blocks);
  const BlockPool& rows = *volume_.layer_rows();
  if (update_.valid() && pipelines_access_ == state_.access() && pipelines_rows_ == rows.access()) return;
  update_ = vk::ComputePipeline(context_, semantic_passes::kUpdateSemantics, pool_constants());
  std::vector<vk::SpecializationConstant> constants = pool_constants();
  constants.push_back({kRowsBlocksPerPageConstant, rows.blocks_per_page()});
  constants.push_back({kRowsAccessConstant, static_cast<uint32_t>(rows.access())});
  vertices_ = vk::ComputePipeline(context_, semantic_passes::kSemanticVertices, constants);
  pipelines_access_ = state_.access();
  pipelines_rows_ = rows.access();
}

uint32_t* SemanticFusion::pixel_memory(VkDeviceSize bytes) {
  if (!pixels_.device().valid() || pixels_.size() < bytes) {
    pixel_texels_ = vk::TexelView();  // the view goes before its buffer
    pixels_ = vk::StagedBuffer(context_, bytes, "semantic pixels");
    pixel_texels_ = vk::TexelView(context_, pixels_.device(), VK_FORMAT_R32G32_UINT, 2 * sizeof(uint32_t));
  }
  return static_cast<uint32_t*>(pixels_.host_data());
}

void SemanticFusion::stage(const SemanticFrame& frame) {
  const VkDeviceSize bytes =
      static_cast<VkDeviceSize>(frame.width) * frame.height * pixel_words(params_.class_count) * sizeof(uint32_t);
  quantize_semantic_pixels(frame, params_.class_count, pixel_memory(bytes));
  staged_width_ = frame.width;
  staged_height_ = frame.height;
}

void SemanticFusion::stage_packed(const uint32_t* records, uint32_t width, uint32_t height) {
  const VkDeviceSize bytes =
      static_cast<VkDeviceSize>(width) * height * pixel_words(params_.class_count) * sizeof(uint32_t);
  std::memcpy(pixel_memory(bytes), records, bytes);
  staged_width_ = width;
  staged_height_ = height;
}

void SemanticFusion::check_frame(const FusionFrame& frame) const {
  if (staged_width_ != frame.width || staged_height_ != frame.height) {
    throw std::invalid_argument("semantic fusion: the staged semantics are " + std::to_string(staged_width_) + "x" +
                                std::to_string(staged_height_) + ", the frame is " + std::to_string(frame.width) +
                                "x" + std::to_string(frame.height));
  }
}

void SemanticFusion::record_upload(vk::CommandRecorder& rec) const {
  const VkDeviceSize bytes = static_cast<VkDeviceSize>(staged_width_) * staged_height_ *
                             pixel_words(params_.class_count) * sizeof(uint32_t);
  pixels_.record_upload(rec, bytes);
}

vk::PassResources SemanticFusion::own_resources() const {
  vk::PassResources r;
  state_.bind(r, "SemanticPool", "SemanticPage", "semantic_texels");
  if (pixel_texels_.binding().view != VK_NULL_HANDLE) r.set("pixel_records", pixel_texels_.binding());
  return r;
}

void SemanticFusion::record_update(vk::CommandRecorder& rec, const LayerUpdate& update) {
  vk::PassResources r = update.resources;
  r.add(own_resources());
  rec.dispatch_indirect(update_, r, *update.work, update.update_args_offset);
}

void SemanticFusion::begin_mesh(TriangleMesh& mesh, uint64_t vertices, uint64_t chunk_vertices) {
  mesh.class_count = params_.class_count;
  mesh.class_confidences.resize(vertices * params_.class_count);
  mesh.reliability.resize(vertices);
  const uint64_t n = std::max<uint64_t>(chunk_vertices, 1);
  const uint64_t confidence_bytes = n * params_.class_count * sizeof(float);
  if (!confidences_out_.valid() || confidences_out_.size() < confidence_bytes) {
    confidences_out_ = vk::Buffer(context_, confidence_bytes, vk::MemoryUse::Readback, "mesh vertex confidences");
  }
  if (!reliability_out_.valid() || reliability_out_.size() < n * sizeof(float)) {
    reliability_out_ = vk::Buffer(context_, n * sizeof(float), vk::MemoryUse::Readback, "mesh vertex reliability");
  }
}

void SemanticFusion::record_vertices(vk::CommandRecorder& rec, const LayerVertices& chunk) {
  vk::PassResources r = chunk.resources;
  r.add(own_resources());
  r.set("Confidences", confidences_out_.whole()).set("Reliability", reliability_out_.whole());
  rec.mark("mesh semantics");
  rec.dispatch(vertices_, r, semantic_passes::VertexPush{chunk.vertex_count},
               vk::grid_for(context_, chunk.vertex_count, 64));
}

void SemanticFusion::read_vertices(TriangleMesh& mesh, const LayerVertices& chunk) const {
  const uint32_t classes = params_.class_count;
  confidences_out_.invalidate();
  reliability_out_.invalidate();
  std::memcpy(&mesh.class_confidences[chunk.first_vertex * classes], confidences_out_.mapped(),
              size_t(chunk.vertex_count) * classes * sizeof(float));
  std::memcpy(&mesh.reliability[chunk.first_vertex], reliability_out_.mapped(), chunk.vertex_count * sizeof(float));
}

std::vector<SemanticBlock> SemanticFusion::download_blocks() const {
  const auto slots = volume_.download_block_slots();
  std::vector<SlotRecord> records(volume_.block_capacity());
  vk::download(context_, volume_.slot_records(), records.data(), records.size() * sizeof(SlotRecord), 0);
  const uint32_t classes = params_.class_count;
  const uint32_t fields = kClasses + class_pairs(classes);
  std::vector<SemanticBlock> out;
  std::vector<uint32_t> words(block_bytes_ / 4), rows(kLayerRowBytes / 4);
  for (const auto& [coord, slot] : slots) {
    state_.read(slot, 0, words.data(), block_bytes_);
    volume_.layer_rows()->read(slot, 0, rows.data(), kLayerRowBytes);
    SemanticBlock b;
    b.coord = coord;
    b.confidences.assign(kBlockVoxels * classes, 0.0f);
    b.other_weight.assign(kBlockVoxels, 0.0f);
    b.layout_weight.assign(kBlockVoxels, 0.0f);
    b.observations.assign(kBlockVoxels, 0.0f);
    for (uint32_t v = 0; v < kBlockVoxels; ++v) {
      if (rows[v / kBlockSide] != records[slot].generation) continue;  // the row's state is stale
      // Field `field` of voxel v: component v % 4 of that field's quad.
      auto word_of = [&](uint32_t field) -> const uint32_t& { return words[4 * ((v / 4) * fields + field) + v % 4]; };
      std::memcpy(&b.other_weight[v], &word_of(kWOther), 4);
      std::memcpy(&b.layout_weight[v], &word_of(kWLayout), 4);
      std::memcpy(&b.observations[v], &word_of(kCount), 4);
      for (uint32_t c = 0; c < classes; ++c) {
        const uint32_t word = word_of(kClasses + c / 2);
        b.confidences[v * classes + c] = static_cast<float>((word >> (16 * (c % 2))) & 0xFFFF) * (1.0f / 65535.0f);
      }
    }
    out.push_back(std::move(b));
  }
  return out;
}

}  // namespace semfuse::engine
