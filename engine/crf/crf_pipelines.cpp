#include "engine/crf/crf_pipelines.h"

#include "engine/crf/crf_passes.h"

namespace semfuse::engine {

const vk::ComputePipeline& CrfPipelines::get(const vk::PassDeclaration& pass,
                                             const std::vector<vk::SpecializationConstant>& constants) {
  std::string key(pass.shader);
  for (const auto& c : constants) {
    // Appended piece by piece: `"literal" + std::string&&` trips GCC 12's
    // false -Wrestrict warning (GCC bug 105329).
    key += ':';
    key += std::to_string(c.id);
    key += '=';
    key += std::to_string(c.value);
  }
  auto it = cache_.find(key);
  if (it != cache_.end()) return *it->second;
  auto pipeline = std::make_unique<vk::ComputePipeline>(context_, pass, constants);
  return *cache_.emplace(key, std::move(pipeline)).first->second;
}

namespace crf_passes {

void set_channel_groups(vk::PassResources& resources, std::string_view name, std::span<const vk::BufferRange> ranges) {
  for (size_t i = 0; i < ranges.size(); ++i) {
    std::string binding(name);
    binding += char('0' + i);
    resources.set(binding, ranges[i]);
  }
}

}  // namespace crf_passes
}  // namespace semfuse::engine
