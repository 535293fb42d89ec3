#pragma once
// Errors raised by the Vulkan layer. Every failing Vulkan call becomes a
// VulkanError that names the call and the VkResult, so a user sees what broke
// rather than a crash.

#include <vulkan/vulkan.h>

#include <stdexcept>
#include <string>

namespace semfuse::engine::vk {

class VulkanError : public std::runtime_error {
 public:
  VulkanError(const std::string& what, VkResult result);
  VkResult result() const { return result_; }

 private:
  VkResult result_;
};

const char* result_name(VkResult result);

// Throws VulkanError when `result` is not VK_SUCCESS.
void check(VkResult result, const char* call);

}  // namespace semfuse::engine::vk

#define SEMFUSE_VK_CHECK(call) ::semfuse::engine::vk::check((call), #call)
