#pragma once
// The CRF's compute pipelines (engine/crf/crf_passes.h), built on first use
// for each combination of specialisation constants a run needs (dimension,
// channel groups per dispatch, semantic targets, accumulate) and kept for
// the lifetime of this object: pipelines cost milliseconds to build on
// lavapipe, dispatches a few microseconds.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/vk/pipeline.h"

namespace semfuse::engine {

class CrfPipelines {
 public:
  explicit CrfPipelines(vk::Context& context) : context_(context) {}

  const vk::ComputePipeline& get(const vk::PassDeclaration& pass,
                                 const std::vector<vk::SpecializationConstant>& constants = {});

 private:
  vk::Context& context_;
  std::map<std::string, std::unique_ptr<vk::ComputePipeline>> cache_;
};

}  // namespace semfuse::engine
