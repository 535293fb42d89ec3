#include "engine/fusion/semantic_fusion.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "engine/vk/commands.h"
#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

// A block's layout (shaders/common/semantic_pool.glsl): 16 header quads,
// then each quad's fields side by side.
constexpr uint32_t kHeaderQuads = 16, kQuads = 128;
constexpr uint32_t kWOther = 0, kWLayout = 1, kCount = 2, kClasses = 3;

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
  return (kHeaderQuads + kQuads * (kClasses + class_pairs(params.class_count))) * 16;
}

SemanticFusion::SemanticFusion(vk::Context& context, SparseVolume& volume, const SemanticParams& params)
    : context_(context), volume_(volume), params_(params) {
  params_.validate();
  block_bytes_ = block_bytes_for(params_);
  volume_.attach_block_state(block_bytes_);
  const uint64_t page_bytes = std::min<uint64_t>({context.limits().max_storage_buffer_range,
                                                  context.limits().max_memory_allocation_size, 1ull << 30});
  blocks_per_page_ = static_cast<uint32_t>(page_bytes / block_bytes_);
  if (params_.blocks_per_page > 0) blocks_per_page_ = std::min(blocks_per_page_, params_.blocks_per_page);
  if (blocks_per_page_ == 0) throw std::runtime_error("semantic fusion: one block's state exceeds a buffer binding");
  work_readback_ = vk::HostReadback<SemanticWorkHeader>(context_, "semantic work readback");
  ensure_capacity();
}

std::vector<vk::SpecializationConstant> SemanticFusion::pool_constants() const {
  return {{3, params_.class_count}, {4, blocks_per_page_}, {5, page_count()}};
}

void SemanticFusion::ensure_capacity() {
  const uint32_t needed = volume_.block_capacity();
  if (needed <= capacity_) return;
  // Like the voxel pool: fill the last page up to its full size, then start
  // new pages. Fresh memory is zeroed, so its headers match no generation.
  page_texels_.clear();  // the views go before their buffers
  vk::CommandRecorder rec(context_, 0);
  rec.begin();
  while (capacity_ < needed) {
    const uint32_t in_last = capacity_ % blocks_per_page_;
    const bool last_is_partial = !pages_.empty() && in_last != 0;
    if (!last_is_partial && pages_.size() == kMaxSemanticPages) {
      // A page is one buffer binding (unless a test asked for smaller ones).
      const uint64_t page_mib = (uint64_t(blocks_per_page_) * block_bytes_) >> 20;
      throw std::runtime_error("semantic fusion: the block pool's " + std::to_string(needed) +
                               " blocks need more than " + std::to_string(kMaxSemanticPages) + " pages of " +
                               std::to_string(blocks_per_page_) + " blocks of semantic state (" +
                               std::to_string(params_.class_count) + " classes, " + std::to_string(page_mib) +
                               " MiB a page); use a larger voxel size, fewer classes or a device with larger " +
                               "buffer bindings");
    }
    const uint32_t page_start = last_is_partial ? capacity_ - in_last : capacity_;
    const uint32_t blocks = std::min(blocks_per_page_, needed - page_start);
    vk::Buffer page(context_, uint64_t(blocks) * block_bytes_, vk::MemoryUse::Device,
                    "semantic page " + std::to_string(page_start / blocks_per_page_));
    rec.fill(page, 0);
    if (last_is_partial) {
      rec.barrier();
      rec.copy(pages_.back(), 0, page, 0, uint64_t(in_last) * block_bytes_);
      rec.barrier();
      rec.submit_and_wait();  // the old page must outlive the copy
      rec.begin();
      pages_.back() = std::move(page);
    } else {
      pages_.push_back(std::move(page));
    }
    capacity_ = page_start + blocks;
  }
  rec.barrier();
  rec.submit_and_wait();
  for (const vk::Buffer& page : pages_) page_texels_.emplace_back(context_, page, VK_FORMAT_R32G32B32A32_UINT, 16);
  for (uint32_t i = 0; i < kMaxSemanticPages; ++i) {
    const uint32_t k = i < pages_.size() ? i : 0;
    page_ranges_[i] = pages_[k].whole();
    page_texel_ranges_[i] = page_texels_[k].binding();
  }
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

void SemanticFusion::reserve_work(uint32_t blocks) {
  constexpr uint64_t kItemBytes = 16;  // a uvec4 (shaders/common/semantic_work.glsl)
  const uint64_t by_binding = (context_.limits().max_storage_buffer_range - sizeof(SemanticWorkHeader)) / kItemBytes;
  const uint32_t wanted = static_cast<uint32_t>(std::min<uint64_t>(blocks, by_binding / kQuads));
  if (wanted <= work_blocks_) return;
  work_ = vk::Buffer(context_, sizeof(SemanticWorkHeader) + uint64_t(wanted) * kQuads * kItemBytes,
                     vk::MemoryUse::Device, "semantic work list");
  work_blocks_ = wanted;
}

void SemanticFusion::record_work_readback(vk::CommandRecorder& rec) const { work_readback_.record(rec, work_); }

SemanticWorkHeader SemanticFusion::work_header() const {
  const SemanticWorkHeader h = work_readback_.read();
  if (h.lost_items != 0) {
    throw std::logic_error("semantic fusion: " + std::to_string(h.lost_items) + " quads did not fit the work list of " +
                           std::to_string(work_blocks_) + " blocks");
  }
  return h;
}

void SemanticFusion::record_upload(vk::CommandRecorder& rec) const {
  const VkDeviceSize bytes = static_cast<VkDeviceSize>(staged_width_) * staged_height_ *
                             pixel_words(params_.class_count) * sizeof(uint32_t);
  pixels_.record_upload(rec, bytes);
}

std::vector<vk::SpecializationConstant> SemanticFusion::integration_constants() const {
  std::vector<vk::SpecializationConstant> constants = pool_constants();
  constants.push_back({6, params_.wall_class < 0 ? 0xFFFFFFFFu : uint32_t(params_.wall_class)});
  constants.push_back({7, params_.floor_class < 0 ? 0xFFFFFFFFu : uint32_t(params_.floor_class)});
  return constants;
}

float SemanticFusion::band_metres(const TsdfParams& tsdf) const {
  return params_.band_voxels > 0.0f ? std::min(params_.band_voxels * tsdf.voxel_size, tsdf.truncation())
                                    : tsdf.truncation();
}

std::vector<SemanticBlock> SemanticFusion::download_blocks() const {
  const auto slots = volume_.download_block_slots();
  std::vector<SlotRecord> records(volume_.block_capacity());
  vk::download(context_, volume_.slot_records(), records.data(), records.size() * sizeof(SlotRecord), 0);
  const uint32_t classes = params_.class_count;
  const uint32_t fields = kClasses + class_pairs(classes);
  std::vector<SemanticBlock> out;
  std::vector<uint32_t> words(block_bytes_ / 4);
  for (const auto& [coord, slot] : slots) {
    vk::download(context_, pages_[slot / blocks_per_page_], words.data(), block_bytes_,
                 uint64_t(slot % blocks_per_page_) * block_bytes_);
    SemanticBlock b;
    b.coord = coord;
    b.confidences.assign(kBlockVoxels * classes, 0.0f);
    b.other_weight.assign(kBlockVoxels, 0.0f);
    b.layout_weight.assign(kBlockVoxels, 0.0f);
    b.observations.assign(kBlockVoxels, 0.0f);
    for (uint32_t v = 0; v < kBlockVoxels; ++v) {
      if (words[v / kBlockSide] != records[slot].generation) continue;  // the row's state is stale
      // Field `field` of voxel v: component v % 4 of that field's quad.
      auto word_of = [&](uint32_t field) -> const uint32_t& {
        return words[4 * (kHeaderQuads + (v / 4) * fields + field) + v % 4];
      };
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
