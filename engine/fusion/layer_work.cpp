#include "engine/fusion/layer_work.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "engine/vk/context.h"

namespace semfuse::engine {
namespace {

constexpr uint64_t kItemBytes = 16;  // a uvec4 (shaders/common/layer_work.glsl)

}  // namespace

LayerWork::LayerWork(vk::Context& context)
    : context_(context), readback_(context, "layer work readback") {
  reserve(1);
}

void LayerWork::reserve(uint32_t blocks) {
  const uint64_t by_binding = (context_.limits().max_storage_buffer_range - sizeof(LayerWorkHeader)) / kItemBytes;
  const uint32_t wanted = static_cast<uint32_t>(std::min<uint64_t>(blocks, by_binding / kLayerQuadsPerBlock));
  if (wanted <= capacity_blocks_) return;
  list_ = vk::Buffer(context_, sizeof(LayerWorkHeader) + uint64_t(wanted) * kLayerQuadsPerBlock * kItemBytes,
                     vk::MemoryUse::Device, "layer work list");
  capacity_blocks_ = wanted;
}

LayerWorkHeader LayerWork::header() const {
  const LayerWorkHeader h = readback_.read();
  if (h.lost_items != 0) {
    throw std::logic_error("voxel layers: " + std::to_string(h.lost_items) + " quads did not fit the work list of " +
                           std::to_string(capacity_blocks_) + " blocks");
  }
  return h;
}

}  // namespace semfuse::engine
