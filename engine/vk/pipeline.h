#pragma once
// Compute pipelines, built once from embedded SPIR-V. Each pipeline's
// resources are buffers at set 0, bindings 0..N-1 (storage buffers, or
// uniform buffers for small read-only constants, possibly arrays of them),
// pushed per dispatch (VK_KHR_push_descriptor), plus one push-constant block.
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

namespace semfuse::engine::vk {

class Context;

// The SPIR-V words of a shader compiled at build time: "fusion/integrate_tsdf"
// for shaders/fusion/integrate_tsdf.comp; graphics stages keep their
// extension, "render/label_mesh.vert" for shaders/render/label_mesh.vert.
std::span<const uint32_t> embedded_shader(std::string_view name);

struct SpecializationConstant {
  uint32_t id = 0;
  uint32_t value = 0;
};

enum class BindingKind { Storage, Uniform, UniformTexel };

inline VkDescriptorType descriptor_type(BindingKind kind) {
  switch (kind) {
    case BindingKind::Uniform:
      return VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    case BindingKind::UniformTexel:
      return VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    case BindingKind::Storage:
      break;
  }
  return VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

struct BindingDesc {
  BindingKind kind = BindingKind::Storage;
  uint32_t count = 1;  // > 1: an array of buffers at this binding
};

// `n` single storage-buffer bindings.
std::vector<BindingDesc> storage_bindings(uint32_t n);

struct ComputePipelineDesc {
  std::string shader;                // e.g. "fusion/integrate_tsdf"
  std::vector<BindingDesc> bindings; // binding i; a dispatch passes one range per array element
  uint32_t push_constant_bytes = 0;  // size of the push-constant block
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
  const std::vector<BindingDesc>& bindings() const { return bindings_; }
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
  std::vector<BindingDesc> bindings_;
  uint32_t descriptor_count_ = 0;
  uint32_t push_constant_bytes_ = 0;
  std::string name_;
};

}  // namespace semfuse::engine::vk
