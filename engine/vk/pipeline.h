#pragma once
// Compute pipelines, built once from embedded SPIR-V. Each pipeline's
// resources are storage buffers at set 0, bindings 0..N-1, pushed per
// dispatch (VK_KHR_push_descriptor), plus one push-constant block. Workgroup
// sizes and other compile-time choices come in as specialization constants.

#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace semfuse::engine::vk {

class Context;

// The SPIR-V words of a shader compiled at build time (shaders/<name>.comp).
std::span<const uint32_t> embedded_shader(std::string_view name);

struct SpecializationConstant {
  uint32_t id = 0;
  uint32_t value = 0;
};

struct ComputePipelineDesc {
  std::string shader;               // e.g. "fusion/integrate_tsdf"
  uint32_t buffer_count = 0;        // storage buffers at bindings 0..buffer_count-1
  uint32_t push_constant_bytes = 0; // size of the push-constant block
  std::vector<SpecializationConstant> constants;
};

class ComputePipeline {
 public:
  ComputePipeline() = default;
  ComputePipeline(Context& context, const ComputePipelineDesc& desc);
  ~ComputePipeline();
  ComputePipeline(ComputePipeline&& other) noexcept;
  ComputePipeline& operator=(ComputePipeline&& other) noexcept;
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;

  VkPipeline handle() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  uint32_t buffer_count() const { return buffer_count_; }
  uint32_t push_constant_bytes() const { return push_constant_bytes_; }
  const std::string& name() const { return name_; }

 private:
  void release();

  Context* context_ = nullptr;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  uint32_t buffer_count_ = 0;
  uint32_t push_constant_bytes_ = 0;
  std::string name_;
};

}  // namespace semfuse::engine::vk
