#pragma once
// Errors raised by the Vulkan layer. Every failing Vulkan call becomes a
// VulkanError that names the call and the VkResult, so a user sees what broke
// rather than a crash.

#include <vulkan/vulkan.h>

#include <cstdint>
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

// An allocation the Context's device-memory limit refused before it was
// made (Context::set_memory_limit).
class MemoryLimitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

const char* result_name(VkResult result);

// `bytes` in MiB with one decimal, e.g. "12.5 MiB", for messages.
std::string mib_text(uint64_t bytes);

// Throws VulkanError when `result` is not VK_SUCCESS.
void check(VkResult result, const char* call);

}  // namespace semfuse::engine::vk

#define SEMFUSE_VK_CHECK(call) ::semfuse::engine::vk::check((call), #call)
