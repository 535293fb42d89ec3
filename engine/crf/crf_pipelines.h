#pragma once
// The CRF's compute pipelines (shaders/crf), built on first use for each
// combination of specialisation constants a run needs (dimension, channel
// groups per dispatch, semantic targets, accumulate) and kept for the
// context's lifetime of this object: pipelines cost milliseconds to build
// on lavapipe, dispatches a few microseconds.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/vk/pipeline.h"

namespace semfuse::engine {

class CrfPipelines {
 public:
  explicit CrfPipelines(vk::Context& context) : context_(context) {}

  // `bindings` storage bindings, binding 0 a uniform buffer when
  // `uniform_first`, and those in `texels` uniform texel buffers.
  const vk::ComputePipeline& get(const std::string& shader, uint32_t bindings, bool uniform_first,
                                 uint32_t push_bytes, const std::vector<vk::SpecializationConstant>& constants,
                                 const std::vector<uint32_t>& texels = {});

 private:
  vk::Context& context_;
  std::map<std::string, std::unique_ptr<vk::ComputePipeline>> cache_;
};

}  // namespace semfuse::engine
