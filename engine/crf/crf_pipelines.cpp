#include "engine/crf/crf_pipelines.h"

namespace semfuse::engine {

const vk::ComputePipeline& CrfPipelines::get(const std::string& shader, uint32_t bindings, bool uniform_first,
                                             uint32_t push_bytes,
                                             const std::vector<vk::SpecializationConstant>& constants,
                                             const std::vector<uint32_t>& texels) {
  std::string key = shader;
  for (const auto& c : constants) {
    // Appended piece by piece: `"literal" + std::string&&` trips GCC 12's
    // false -Wrestrict warning (GCC bug 105329).
    key += ':';
    key += std::to_string(c.id);
    key += '=';
    key += std::to_string(c.value);
  }
  auto it = cache_.find(key);
  if (it != cache_.end()) return *it->second->pipeline;
  auto entry = std::make_unique<Entry>();
  entry->shader = shader;
  for (uint32_t i = 0; i < bindings; ++i) entry->names.push_back(std::to_string(i));
  for (uint32_t i = 0; i < bindings; ++i) entry->bindings.push_back(vk::storage(entry->names[i]));
  if (uniform_first) entry->bindings[0].kind = vk::BindingKind::Uniform;
  for (uint32_t t : texels) entry->bindings.at(t).kind = vk::BindingKind::UniformTexel;
  entry->pipeline = std::make_unique<vk::ComputePipeline>(
      context_, vk::PassDeclaration{entry->shader, entry->bindings, push_bytes}, constants);
  return *cache_.emplace(key, std::move(entry)).first->second->pipeline;
}

vk::PassResources positional(std::span<const vk::BufferRange> ranges) {
  vk::PassResources r;
  for (size_t i = 0; i < ranges.size(); ++i) r.set(std::to_string(i), ranges[i]);
  return r;
}

}  // namespace semfuse::engine
