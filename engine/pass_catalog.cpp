#include "engine/pass_catalog.h"

#include "engine/crf/crf_passes.h"
#include "engine/fusion/fusion_passes.h"
#include "engine/fusion/semantic_passes.h"
#include "engine/map/map_passes.h"
#include "engine/mesh/mesh_passes.h"
#include "engine/vk/vk_passes.h"

namespace semfuse::engine {

std::vector<const vk::PassDeclaration*> all_pass_declarations() {
  std::vector<const vk::PassDeclaration*> all;
  for (const auto& module : {std::span<const vk::PassDeclaration* const>(vk_passes::kAll),
                             std::span<const vk::PassDeclaration* const>(map_passes::kAll),
                             std::span<const vk::PassDeclaration* const>(fusion_passes::kAll),
                             std::span<const vk::PassDeclaration* const>(semantic_passes::kAll),
                             std::span<const vk::PassDeclaration* const>(mesh_passes::kAll),
                             std::span<const vk::PassDeclaration* const>(crf_passes::kAll)}) {
    all.insert(all.end(), module.begin(), module.end());
  }
  return all;
}

}  // namespace semfuse::engine
