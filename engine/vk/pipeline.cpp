#include "engine/vk/pipeline.h"

#include <stdexcept>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "engine/vk/error.h"

namespace semfuse::engine::vk {

ComputePipeline::ComputePipeline(Context& context, const PassDeclaration& declaration,
                                 std::vector<SpecializationConstant> constants)
    : context_(&context),
      bindings_(declaration.bindings.begin(), declaration.bindings.end()),
      push_constant_bytes_(declaration.push_constant_bytes),
      name_(declaration.shader) {
  VkDevice device = context.device();
  if (push_constant_bytes_ > context.limits().max_push_constants_size) {
    throw std::runtime_error("pipeline '" + name_ + "' needs " +
                             std::to_string(push_constant_bytes_) +
                             " bytes of push constants, over the device's limit");
  }
  const std::span<const uint32_t> code = embedded_shader(name_);

  std::vector<VkDescriptorSetLayoutBinding> bindings(bindings_.size());
  for (uint32_t i = 0; i < bindings_.size(); ++i) {
    bindings[i].binding = i;
    bindings[i].descriptorType = descriptor_type(bindings_[i].kind);
    bindings[i].descriptorCount = bindings_[i].count;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    descriptor_count_ += bindings_[i].count;
  }
  // Every pass pushes its descriptors (VK_KHR_push_descriptor).
  if (descriptor_count_ > context.limits().max_push_descriptors) {
    throw std::runtime_error("pipeline '" + name_ + "' takes " + std::to_string(descriptor_count_) +
                             " descriptors, over the device's limit of " +
                             std::to_string(context.limits().max_push_descriptors) + " pushed descriptors");
  }
  VkDescriptorSetLayoutCreateInfo dsl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  dsl.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  dsl.bindingCount = static_cast<uint32_t>(bindings.size());
  dsl.pBindings = bindings.data();
  SEMFUSE_VK_CHECK(vkCreateDescriptorSetLayout(device, &dsl, nullptr, &set_layout_));

  VkPushConstantRange pcr{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_constant_bytes_};
  VkPipelineLayoutCreateInfo plci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  plci.setLayoutCount = 1;
  plci.pSetLayouts = &set_layout_;
  plci.pushConstantRangeCount = push_constant_bytes_ > 0 ? 1 : 0;
  plci.pPushConstantRanges = &pcr;
  SEMFUSE_VK_CHECK(vkCreatePipelineLayout(device, &plci, nullptr, &layout_));

  VkShaderModuleCreateInfo smci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  smci.codeSize = code.size() * sizeof(uint32_t);
  smci.pCode = code.data();
  VkShaderModule module = VK_NULL_HANDLE;
  SEMFUSE_VK_CHECK(vkCreateShaderModule(device, &smci, nullptr, &module));

  std::vector<VkSpecializationMapEntry> entries;
  std::vector<uint32_t> values;
  for (const auto& c : constants) {
    entries.push_back({c.id, static_cast<uint32_t>(values.size() * sizeof(uint32_t)), sizeof(uint32_t)});
    values.push_back(c.value);
  }
  VkSpecializationInfo spec{};
  spec.mapEntryCount = static_cast<uint32_t>(entries.size());
  spec.pMapEntries = entries.data();
  spec.dataSize = values.size() * sizeof(uint32_t);
  spec.pData = values.data();

  VkComputePipelineCreateInfo cpci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  cpci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  cpci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  cpci.stage.module = module;
  cpci.stage.pName = "main";
  cpci.stage.pSpecializationInfo = entries.empty() ? nullptr : &spec;
  cpci.layout = layout_;
  const Stopwatch clock;
  const VkResult r = vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &cpci, nullptr, &pipeline_);
  // Drivers that compile at pipeline creation (lavapipe runs LLVM here) make
  // this cost worth seeing: SEMFUSE_LOG_PIPELINES=1 prints it.
  if (const char* log = std::getenv("SEMFUSE_LOG_PIPELINES"); log && *log && *log != '0') {
    std::fprintf(stderr, "semfuse: pipeline %s built in %.1f ms\n", name_.c_str(), clock.elapsed_ms());
  }
  vkDestroyShaderModule(device, module, nullptr);
  if (r != VK_SUCCESS) {
    release();
    check(r, ("vkCreateComputePipelines(" + name_ + ")").c_str());
  }
}

ComputePipeline::~ComputePipeline() { release(); }

ComputePipeline::ComputePipeline(ComputePipeline&& other) noexcept { *this = std::move(other); }

ComputePipeline& ComputePipeline::operator=(ComputePipeline&& other) noexcept {
  if (this != &other) {
    release();
    context_ = std::exchange(other.context_, nullptr);
    set_layout_ = std::exchange(other.set_layout_, VK_NULL_HANDLE);
    layout_ = std::exchange(other.layout_, VK_NULL_HANDLE);
    pipeline_ = std::exchange(other.pipeline_, VK_NULL_HANDLE);
    bindings_ = std::move(other.bindings_);
    descriptor_count_ = other.descriptor_count_;
    push_constant_bytes_ = other.push_constant_bytes_;
    name_ = std::move(other.name_);
  }
  return *this;
}

void ComputePipeline::release() {
  if (!context_) return;
  VkDevice device = context_->device();
  if (pipeline_) vkDestroyPipeline(device, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(device, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(device, set_layout_, nullptr);
  pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  context_ = nullptr;
}

}  // namespace semfuse::engine::vk
