#pragma once
// The CRF's compute pipelines (shaders/crf), built on first use for each
// combination of specialisation constants a run needs (dimension, channel
// groups per dispatch, semantic targets, accumulate) and kept for the
// context's lifetime of this object: pipelines cost milliseconds to build
// on lavapipe, dispatches a few microseconds.
//
// Transitional: bindings are still given by position (binding i named "i",
// filled by positional()); engine/crf/crf_passes.h replaces this.

#include <cstdint>
#include <initializer_list>
#include <map>
#include <memory>
#include <span>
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
  struct Entry {
    std::string shader;
    std::vector<std::string> names;
    std::vector<vk::PassBinding> bindings;
    std::unique_ptr<vk::ComputePipeline> pipeline;
  };
  vk::Context& context_;
  std::map<std::string, std::unique_ptr<Entry>> cache_;
};

// Buffers for a pipeline of CrfPipelines::get, binding i from ranges[i].
vk::PassResources positional(std::span<const vk::BufferRange> ranges);
inline vk::PassResources positional(std::initializer_list<vk::BufferRange> ranges) {
  return positional(std::span<const vk::BufferRange>(ranges.begin(), ranges.size()));
}

}  // namespace semfuse::engine
