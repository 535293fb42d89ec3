#include "engine/vk/context.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "engine/vk/error.h"

namespace semfuse::engine::vk {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool env_flag(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && std::strcmp(v, "") != 0 && std::strcmp(v, "0") != 0;
}

int type_rank(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

bool has_layer(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceLayerProperties(&count, nullptr);
  std::vector<VkLayerProperties> layers(count);
  vkEnumerateInstanceLayerProperties(&count, layers.data());
  for (const auto& l : layers) {
    if (std::strcmp(l.layerName, name) == 0) return true;
  }
  return false;
}

bool layer_has_extension(const char* layer, const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceExtensionProperties(layer, &count, nullptr);
  std::vector<VkExtensionProperties> extensions(count);
  vkEnumerateInstanceExtensionProperties(layer, &count, extensions.data());
  for (const auto& e : extensions) {
    if (std::strcmp(e.extensionName, name) == 0) return true;
  }
  return false;
}

bool has_device_extension(VkPhysicalDevice pd, const char* name) {
  uint32_t count = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> exts(count);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &count, exts.data());
  for (const auto& e : exts) {
    if (std::strcmp(e.extensionName, name) == 0) return true;
  }
  return false;
}

// A queue family that can run compute shaders; prefers one that also does
// graphics (the renderer shares it), then one with timestamps.
int compute_queue_family(VkPhysicalDevice pd) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &count, families.data());
  int best = -1;
  int best_score = -1;
  for (uint32_t i = 0; i < count; ++i) {
    const auto flags = families[i].queueFlags;
    if (!(flags & VK_QUEUE_COMPUTE_BIT)) continue;
    const int score = ((flags & VK_QUEUE_GRAPHICS_BIT) ? 2 : 0) + (families[i].timestampValidBits > 0 ? 1 : 0);
    if (score > best_score) {
      best = static_cast<int>(i);
      best_score = score;
    }
  }
  return best;
}

// What `pd` lacks of semfuse's requirements; empty when usable.
std::string missing_requirements(VkPhysicalDevice pd) {
  std::vector<std::string> missing;
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(pd, &props);
  if (props.apiVersion < VK_API_VERSION_1_2) missing.push_back("Vulkan 1.2");
  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  if (props.apiVersion >= VK_API_VERSION_1_2) {
    f2.pNext = &f12;
    vkGetPhysicalDeviceFeatures2(pd, &f2);
    if (!f12.shaderBufferInt64Atomics) missing.push_back("shaderBufferInt64Atomics");
    if (!f2.features.shaderInt64) missing.push_back("shaderInt64");
    // The block pools (engine/map/block_pool.h) are reached through addresses.
    if (!f12.bufferDeviceAddress) missing.push_back("bufferDeviceAddress");
  }
  VkPhysicalDeviceSubgroupProperties sub{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p2.pNext = &sub;
  vkGetPhysicalDeviceProperties2(pd, &p2);
  const VkSubgroupFeatureFlags needed_subgroup = VK_SUBGROUP_FEATURE_BASIC_BIT | VK_SUBGROUP_FEATURE_VOTE_BIT;
  if ((sub.supportedOperations & needed_subgroup) != needed_subgroup ||
      !(sub.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT)) {
    missing.push_back("subgroup basic and vote operations in compute shaders");
  }
  if (!has_device_extension(pd, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME)) {
    missing.push_back(VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
  }
  if (compute_queue_family(pd) < 0) missing.push_back("a compute queue");
  std::string out;
  for (const auto& m : missing) out += (out.empty() ? "" : ", ") + m;
  return out;
}

VKAPI_ATTR VkBool32 VKAPI_CALL debug_callback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT,
                                              const VkDebugUtilsMessengerCallbackDataEXT* data,
                                              void* user) {
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    auto* ctx = static_cast<Context*>(user);
    ctx->record_validation_message(data->pMessage ? data->pMessage : "(no message)");
  }
  return VK_FALSE;
}

// Device `index` of the enumeration, as list_physical_devices and the
// device choice describe it.
PhysicalDeviceSummary summarize(VkPhysicalDevice pd, uint32_t index) {
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(pd, &props);
  PhysicalDeviceSummary s;
  s.index = index;
  s.name = props.deviceName;
  s.type = props.deviceType;
  s.api_version = props.apiVersion;
  s.missing = missing_requirements(pd);
  s.usable = s.missing.empty();
  return s;
}

}  // namespace

const char* device_type_name(VkPhysicalDeviceType type) {
  switch (type) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

std::vector<PhysicalDeviceSummary> list_physical_devices() {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "semfuse";
  app.apiVersion = VK_API_VERSION_1_2;
  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pApplicationInfo = &app;
  VkInstance instance = VK_NULL_HANDLE;
  SEMFUSE_VK_CHECK(vkCreateInstance(&ici, nullptr, &instance));
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  vkEnumeratePhysicalDevices(instance, &count, devices.data());
  std::vector<PhysicalDeviceSummary> out;
  for (uint32_t i = 0; i < count; ++i) out.push_back(summarize(devices[i], i));
  vkDestroyInstance(instance, nullptr);
  return out;
}

Context::Context(const ContextOptions& options)
    : log_device_(options.log_device),
      map_device_memory_(options.map_device_memory &&
                         !(options.map_device_memory_from_environment && env_flag("SEMFUSE_UNMAPPED_DEVICE_MEMORY"))) {
  bool want_validation = options.validation;
  if (options.validation_from_environment && env_flag("SEMFUSE_VALIDATION")) want_validation = true;
  std::string selector = options.device_selector;
  if (selector.empty()) {
    if (const char* env = std::getenv("SEMFUSE_DEVICE")) selector = env;
  }
  try {
    create_instance(want_validation);
    pick_physical_device(selector);
    create_device();
  } catch (...) {
    destroy();
    throw;
  }
}

Context::~Context() { destroy(); }

void Context::destroy() {
  if (device_ != VK_NULL_HANDLE) {
    vkDeviceWaitIdle(device_);
    if (command_pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device_, command_pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
    device_ = VK_NULL_HANDLE;
  }
  if (messenger_ != VK_NULL_HANDLE) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_ != VK_NULL_HANDLE) {
    vkDestroyInstance(instance_, nullptr);
    instance_ = VK_NULL_HANDLE;
  }
}

void Context::create_instance(bool want_validation) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "semfuse";
  app.pEngineName = "semfuse";
  app.apiVersion = VK_API_VERSION_1_2;

  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  if (want_validation) {
    if (has_layer(kValidationLayer)) {
      layers.push_back(kValidationLayer);
      extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
      validation_enabled_ = true;
      // Synchronization validation too: lavapipe runs a command buffer's
      // passes one after another, so a missing barrier shows nowhere else
      // before it reaches a GPU.
      sync_validation_enabled_ = layer_has_extension(kValidationLayer, VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
      if (sync_validation_enabled_) extensions.push_back(VK_EXT_VALIDATION_FEATURES_EXTENSION_NAME);
    } else {
      std::fprintf(stderr,
                   "semfuse: SEMFUSE_VALIDATION is set but %s is not installed "
                   "(Debian: vulkan-validationlayers); running without it\n",
                   kValidationLayer);
    }
  }

  VkDebugUtilsMessengerCreateInfoEXT dci{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  dci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                        VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  dci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                    VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT;
  dci.pfnUserCallback = debug_callback;
  dci.pUserData = this;

  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ici.ppEnabledLayerNames = layers.data();
  ici.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ici.ppEnabledExtensionNames = extensions.data();
  const VkValidationFeatureEnableEXT enables[] = {VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT};
  VkValidationFeaturesEXT features{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  features.enabledValidationFeatureCount = 1;
  features.pEnabledValidationFeatures = enables;
  features.pNext = &dci;
  // The messenger in the chain also catches create/destroy-instance messages.
  if (validation_enabled_) ici.pNext = sync_validation_enabled_ ? static_cast<const void*>(&features) : &dci;
  VkResult r = vkCreateInstance(&ici, nullptr, &instance_);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER) {
    throw VulkanError(
        "no Vulkan driver found: install mesa-vulkan-drivers (lavapipe) or a GPU driver", r);
  }
  SEMFUSE_VK_CHECK(r);

  if (validation_enabled_) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
    if (create) SEMFUSE_VK_CHECK(create(instance_, &dci, nullptr, &messenger_));
  }
}

void Context::pick_physical_device(const std::string& selector) {
  uint32_t count = 0;
  SEMFUSE_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, nullptr));
  std::vector<VkPhysicalDevice> devices(count);
  SEMFUSE_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, devices.data()));
  if (count == 0) {
    throw std::runtime_error(
        "no Vulkan device found: install mesa-vulkan-drivers (lavapipe) or a GPU driver");
  }

  std::vector<PhysicalDeviceSummary> summaries;
  for (uint32_t i = 0; i < count; ++i) summaries.push_back(summarize(devices[i], i));

  int chosen = -1;
  if (!selector.empty()) {
    const bool numeric = std::all_of(selector.begin(), selector.end(),
                                     [](unsigned char c) { return std::isdigit(c); });
    for (const auto& s : summaries) {
      const bool match = numeric ? s.index == static_cast<uint32_t>(std::stoul(selector))
                                 : lower(s.name).find(lower(selector)) != std::string::npos;
      if (match) {
        chosen = static_cast<int>(s.index);
        break;
      }
    }
    if (chosen < 0) {
      std::string names;
      for (const auto& s : summaries) names += "\n  " + std::to_string(s.index) + ": " + s.name;
      throw std::runtime_error("SEMFUSE_DEVICE='" + selector + "' matches no Vulkan device; have:" + names);
    }
    if (!summaries[chosen].usable) {
      throw std::runtime_error("Vulkan device '" + summaries[chosen].name +
                               "' lacks what semfuse needs: " + summaries[chosen].missing);
    }
  } else {
    for (const auto& s : summaries) {
      if (!s.usable) continue;
      if (chosen < 0 || type_rank(s.type) < type_rank(summaries[chosen].type)) {
        chosen = static_cast<int>(s.index);
      }
    }
    if (chosen < 0) {
      std::string why;
      for (const auto& s : summaries) why += "\n  " + s.name + ": lacks " + s.missing;
      throw std::runtime_error("no usable Vulkan device:" + why);
    }
  }

  physical_device_ = devices[chosen];
  summary_ = summaries[chosen];

  VkPhysicalDeviceMaintenance3Properties m3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
  VkPhysicalDevicePushDescriptorPropertiesKHR push{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PUSH_DESCRIPTOR_PROPERTIES_KHR};
  m3.pNext = &push;
  VkPhysicalDeviceSubgroupProperties sub{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  sub.pNext = &m3;
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p2.pNext = &sub;
  vkGetPhysicalDeviceProperties2(physical_device_, &p2);
  const VkPhysicalDeviceLimits& l = p2.properties.limits;
  limits_.max_storage_buffer_range = l.maxStorageBufferRange;
  limits_.max_memory_allocation_size = m3.maxMemoryAllocationSize;
  // Vulkan 1.2 has no maxBufferSize query (maintenance4 adds it); a buffer is
  // never larger than one allocation here, so that bound is the one to use.
  limits_.max_buffer_size = m3.maxMemoryAllocationSize;
  for (int i = 0; i < 3; ++i) limits_.max_workgroup_count[i] = l.maxComputeWorkGroupCount[i];
  limits_.max_workgroup_invocations = l.maxComputeWorkGroupInvocations;
  limits_.max_push_constants_size = l.maxPushConstantsSize;
  limits_.max_texel_buffer_elements = l.maxTexelBufferElements;
  limits_.max_push_descriptors = push.maxPushDescriptors;
  limits_.timestamp_period_ns = l.timestampPeriod;

  vkGetPhysicalDeviceMemoryProperties(physical_device_, &memory_properties_);
  for (uint32_t h = 0; h < memory_properties_.memoryHeapCount; ++h) {
    const auto& heap = memory_properties_.memoryHeaps[h];
    if (heap.flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) {
      limits_.device_local_heap_bytes = std::max(limits_.device_local_heap_bytes, heap.size);
    }
  }

  if (log_device_) {
    std::fprintf(stderr, "semfuse: Vulkan device %u: %s (%s)%s%s\n", summary_.index, summary_.name.c_str(),
                 device_type_name(summary_.type),
                 !validation_enabled_        ? ""
                 : sync_validation_enabled_ ? ", validation on (synchronization too)"
                                            : ", validation on",
                 map_device_memory_ ? "" : ", device memory unmapped");
  }
}

void Context::create_device() {
  queue_family_ = static_cast<uint32_t>(compute_queue_family(physical_device_));
  uint32_t family_count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &family_count, nullptr);
  std::vector<VkQueueFamilyProperties> families(family_count);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_device_, &family_count, families.data());
  limits_.timestamps_supported = families[queue_family_].timestampValidBits > 0;
  queue_flags_ = families[queue_family_].queueFlags;

  // Indexed draws over meshes of more than 2^24 vertices need the full
  // 32-bit index range; enable it where the device has it. Without it,
  // 2^24 - 1 is what every device guarantees.
  VkPhysicalDeviceFeatures supported{};
  vkGetPhysicalDeviceFeatures(physical_device_, &supported);
  limits_.max_draw_indexed_index_value = supported.fullDrawIndexUint32 ? UINT32_MAX - 1 : (1u << 24) - 1;
  limits_.fragment_primitive_id = supported.geometryShader == VK_TRUE;

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = queue_family_;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;

  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  f12.shaderBufferInt64Atomics = VK_TRUE;
  f12.bufferDeviceAddress = VK_TRUE;
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  f2.pNext = &f12;
  f2.features.shaderInt64 = VK_TRUE;
  f2.features.fullDrawIndexUint32 = supported.fullDrawIndexUint32;
  f2.features.geometryShader = supported.geometryShader;

  const char* extensions[] = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  dci.pNext = &f2;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.enabledExtensionCount = 1;
  dci.ppEnabledExtensionNames = extensions;
  SEMFUSE_VK_CHECK(vkCreateDevice(physical_device_, &dci, nullptr, &device_));
  vkGetDeviceQueue(device_, queue_family_, 0, &queue_);

  cmd_push_descriptor_set = reinterpret_cast<PFN_vkCmdPushDescriptorSetKHR>(
      vkGetDeviceProcAddr(device_, "vkCmdPushDescriptorSetKHR"));
  if (!cmd_push_descriptor_set) {
    throw std::runtime_error("Vulkan device '" + summary_.name + "' has no vkCmdPushDescriptorSetKHR");
  }

  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = queue_family_;
  SEMFUSE_VK_CHECK(vkCreateCommandPool(device_, &pci, nullptr, &command_pool_));
}

uint32_t Context::memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                              VkMemoryPropertyFlags preferred) const {
  int fallback = -1;
  for (uint32_t i = 0; i < memory_properties_.memoryTypeCount; ++i) {
    if (!(type_bits & (1u << i))) continue;
    const auto flags = memory_properties_.memoryTypes[i].propertyFlags;
    if ((flags & required) != required) continue;
    if ((flags & preferred) == preferred) return i;
    if (fallback < 0) fallback = static_cast<int>(i);
  }
  if (fallback < 0) throw std::runtime_error("no Vulkan memory type with the required properties");
  return static_cast<uint32_t>(fallback);
}

VkMemoryPropertyFlags Context::memory_type_flags(uint32_t index) const {
  return memory_properties_.memoryTypes[index].propertyFlags;
}

void Context::note_allocation(VkDeviceSize bytes) {
  const VkDeviceSize now = allocated_bytes_.fetch_add(bytes) + bytes;
  VkDeviceSize peak = peak_allocated_bytes_.load();
  while (now > peak && !peak_allocated_bytes_.compare_exchange_weak(peak, now)) {
  }
}

void Context::note_free(VkDeviceSize bytes) { allocated_bytes_.fetch_sub(bytes); }

void Context::set_memory_limit(VkDeviceSize bytes, std::string reason) {
  std::lock_guard<std::mutex> lock(limit_mutex_);
  memory_limit_.store(bytes);
  limit_reason_ = std::move(reason);
}

void Context::check_allocation(VkDeviceSize bytes, const std::string& what) const {
  const VkDeviceSize limit = memory_limit_.load();
  if (limit == 0) return;
  const VkDeviceSize held = allocated_bytes_.load();
  if (held <= limit && bytes <= limit - held) return;
  const std::string reason = memory_limit_reason();
  throw MemoryLimitError("device memory: " + what + " (" + mib_text(bytes) + ") would take the memory held to " +
                         mib_text(held + bytes) + ", over the limit of " + mib_text(limit) +
                         (reason.empty() ? std::string() : " " + reason));
}

std::string Context::memory_limit_reason() const {
  std::lock_guard<std::mutex> lock(limit_mutex_);
  return limit_reason_;
}

ScopedMemoryLimit::ScopedMemoryLimit(Context& context, VkDeviceSize bytes, std::string reason)
    : context_(context), previous_bytes_(context.memory_limit()), previous_reason_(context.memory_limit_reason()) {
  context_.set_memory_limit(bytes, std::move(reason));
}

ScopedMemoryLimit::~ScopedMemoryLimit() { context_.set_memory_limit(previous_bytes_, previous_reason_); }

std::vector<std::string> Context::validation_messages() const {
  std::lock_guard<std::mutex> lock(messages_mutex_);
  return validation_messages_;
}

void Context::clear_validation_messages() {
  std::lock_guard<std::mutex> lock(messages_mutex_);
  validation_messages_.clear();
}

void Context::record_validation_message(std::string message) {
  std::fprintf(stderr, "semfuse: Vulkan validation: %s\n", message.c_str());
  std::lock_guard<std::mutex> lock(messages_mutex_);
  validation_messages_.push_back(std::move(message));
}

}  // namespace semfuse::engine::vk
