#pragma once
// Compute pipelines, built once from embedded SPIR-V and a pass declaration
// (engine/vk/pass.h). Each pipeline's resources are buffers at set 0,
// bindings 0..N-1 (storage buffers, uniform buffers for small read-only
// constants, uniform texel buffers; possibly arrays of them), pushed per
// dispatch (VK_KHR_push_descriptor), plus one push-constant block.
// Workgroup sizes and other compile-time choices come in as specialization
// constants.
//
// Why uniform buffers matter: lavapipe reads a storage buffer one lane at a
// time even at a uniform offset, but reads a uniform buffer at a uniform
// offset once for all lanes.

#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/vk/pass.h"

namespace semfuse::engine::vk {

class Context;

// The SPIR-V words of a shader compiled at build time: "fusion/integrate_tsdf"
// for shaders/fusion/integrate_tsdf.comp; graphics stages keep their
// extension, "render/label_mesh.vert" for shaders/render/label_mesh.vert.
std::span<const uint32_t> embedded_shader(std::string_view name);
// Every embedded shader's name, in that form.
std::vector<std::string_view> embedded_shader_names();

struct SpecializationConstant {
  uint32_t id = 0;
  uint32_t value = 0;
};

class ComputePipeline {
 public:
  ComputePipeline() = default;
  // The pass `declaration` with its specialisation constants. The
  // declaration's names must outlive the pipeline (the constexpr tables of
  // the *_passes.h headers do).
  ComputePipeline(Context& context, const PassDeclaration& declaration,
                  std::vector<SpecializationConstant> constants = {});
  ~ComputePipeline();
  ComputePipeline(ComputePipeline&& other) noexcept;
  ComputePipeline& operator=(ComputePipeline&& other) noexcept;
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;

  bool valid() const { return pipeline_ != VK_NULL_HANDLE; }
  VkPipeline handle() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  // The declaration it was built from (its bindings copied).
  PassDeclaration declaration() const { return {name_, bindings_, push_constant_bytes_}; }
  const std::vector<PassBinding>& bindings() const { return bindings_; }
  // Buffer ranges one dispatch passes: the sum of the bindings' counts.
  uint32_t descriptor_count() const { return descriptor_count_; }
  uint32_t push_constant_bytes() const { return push_constant_bytes_; }
  const std::string& name() const { return name_; }

 private:
  void release();

  Context* context_ = nullptr;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  std::vector<PassBinding> bindings_;
  uint32_t descriptor_count_ = 0;
  uint32_t push_constant_bytes_ = 0;
  std::string name_;
};

}  // namespace semfuse::engine::vk
