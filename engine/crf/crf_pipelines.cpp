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
  if (it != cache_.end()) return *it->second;
  std::vector<vk::BindingDesc> b = vk::storage_bindings(bindings);
  if (uniform_first) b[0].kind = vk::BindingKind::Uniform;
  for (uint32_t t : texels) b.at(t).kind = vk::BindingKind::UniformTexel;
  auto pipeline = std::make_unique<vk::ComputePipeline>(context_, vk::ComputePipelineDesc{shader, b, push_bytes, constants});
  return *cache_.emplace(key, std::move(pipeline)).first->second;
}

}  // namespace semfuse::engine
