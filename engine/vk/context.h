#pragma once
// The Vulkan context: one headless instance, one chosen physical device, one
// logical device with a compute queue (that also does graphics where the
// device allows, for engine/render). It owns device selection
// (SEMFUSE_DEVICE), the optional Khronos validation layer (SEMFUSE_VALIDATION)
// and the limits every other module must respect (maxStorageBufferRange,
// maxMemoryAllocationSize, workgroup counts). It also keeps the tally of
// device memory so a run can report its peak, and an optional limit on it
// that every allocation is checked against before it is made.

#include <vulkan/vulkan.h>

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace semfuse::engine::vk {

struct DeviceLimits {
  VkDeviceSize max_storage_buffer_range = 0;
  VkDeviceSize max_memory_allocation_size = 0;
  VkDeviceSize max_buffer_size = 0;
  uint32_t max_workgroup_count[3] = {0, 0, 0};
  uint32_t max_workgroup_invocations = 0;
  uint32_t max_push_constants_size = 0;
  uint32_t max_texel_buffer_elements = 0;  // texels one texel-buffer view may address
  uint32_t max_push_descriptors = 0;       // descriptors one pipeline may take (32 on lavapipe and NVIDIA)
  double timestamp_period_ns = 0.0;   // nanoseconds per timestamp tick
  bool timestamps_supported = false;  // on the compute queue
  VkDeviceSize device_local_heap_bytes = 0;  // the largest device-local heap
  // The largest index value an indexed draw may use: 2^32 - 2 with
  // fullDrawIndexUint32 (enabled where supported; 2^32 - 1 is the primitive
  // restart value), else 2^24 - 1, the least maxDrawIndexedIndexValue.
  uint32_t max_draw_indexed_index_value = 0;
  // A fragment shader may read gl_PrimitiveID (SPIR-V's Geometry capability,
  // the geometryShader feature; enabled where supported): the renderer's
  // triangle-id output needs it.
  bool fragment_primitive_id = false;
};

struct PhysicalDeviceSummary {
  uint32_t index = 0;
  std::string name;
  VkPhysicalDeviceType type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  uint32_t api_version = 0;
  bool usable = false;        // has every feature semfuse needs
  std::string missing;        // what it lacks, when not usable
};

struct ContextOptions {
  // Index or case-insensitive name substring of the device to use. Empty:
  // the SEMFUSE_DEVICE environment variable, else the best usable device
  // (discrete GPU, then integrated, then virtual, then CPU such as lavapipe).
  std::string device_selector;
  // Enable VK_LAYER_KHRONOS_validation. Default: SEMFUSE_VALIDATION=1.
  bool validation = false;
  bool validation_from_environment = true;
  // Print the chosen device on stderr.
  bool log_device = true;
  // Map device memory where it is host-visible (lavapipe, integrated GPUs,
  // resizable BAR), so uploads and readbacks skip the staging copies. Off,
  // every device buffer is left unmapped, as on a discrete GPU without
  // host-visible device memory: this runs the staging paths on any device,
  // which is how the tests check them on lavapipe. Default: on, off when
  // SEMFUSE_UNMAPPED_DEVICE_MEMORY=1.
  bool map_device_memory = true;
  bool map_device_memory_from_environment = true;
};

const char* device_type_name(VkPhysicalDeviceType type);

class Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical_device() const { return physical_device_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  // What the one queue can do: always compute; graphics where the device's
  // families allow (the renderer needs it, see compute_queue_family).
  VkQueueFlags queue_flags() const { return queue_flags_; }
  VkCommandPool command_pool() const { return command_pool_; }
  const DeviceLimits& limits() const { return limits_; }
  const PhysicalDeviceSummary& device_summary() const { return summary_; }
  const std::string& device_name() const { return summary_.name; }
  bool is_cpu_device() const { return summary_.type == VK_PHYSICAL_DEVICE_TYPE_CPU; }
  // Whether buffers of MemoryUse::Device are mapped where the memory allows
  // (ContextOptions::map_device_memory).
  bool maps_device_memory() const { return map_device_memory_; }

  // Memory type index with all of `required` flags (and, preferably, all of
  // `preferred`); throws when none exists.
  uint32_t memory_type(uint32_t type_bits, VkMemoryPropertyFlags required,
                       VkMemoryPropertyFlags preferred) const;
  VkMemoryPropertyFlags memory_type_flags(uint32_t index) const;

  // Device memory bookkeeping, updated by Buffer.
  void note_allocation(VkDeviceSize bytes);
  void note_free(VkDeviceSize bytes);
  VkDeviceSize allocated_bytes() const { return allocated_bytes_.load(); }
  VkDeviceSize peak_allocated_bytes() const { return peak_allocated_bytes_.load(); }
  // A limit on the device memory held at once, 0 for none (the default).
  // `reason` says whose limit it is and how to raise it; it ends the
  // message of the MemoryLimitError an allocation past the limit throws.
  void set_memory_limit(VkDeviceSize bytes, std::string reason);
  VkDeviceSize memory_limit() const { return memory_limit_.load(); }
  std::string memory_limit_reason() const;
  // Throws MemoryLimitError, naming `what`, when `bytes` more would take the
  // device memory held past the limit. Buffer and Image call it before
  // they allocate.
  void check_allocation(VkDeviceSize bytes, const std::string& what) const;

  // Validation: warnings and errors the layer reported so far.
  bool validation_enabled() const { return validation_enabled_; }
  bool sync_validation_enabled() const { return sync_validation_enabled_; }
  std::vector<std::string> validation_messages() const;
  void clear_validation_messages();

  PFN_vkCmdPushDescriptorSetKHR cmd_push_descriptor_set = nullptr;

  // Internal: called from the debug messenger.
  void record_validation_message(std::string message);

 private:
  void create_instance(bool want_validation);
  void pick_physical_device(const std::string& selector);
  void create_device();
  void destroy();

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkQueueFlags queue_flags_ = 0;
  VkCommandPool command_pool_ = VK_NULL_HANDLE;
  DeviceLimits limits_;
  PhysicalDeviceSummary summary_;
  VkPhysicalDeviceMemoryProperties memory_properties_{};
  bool validation_enabled_ = false;
  bool sync_validation_enabled_ = false;  // the layer's synchronization checks too
  bool log_device_ = true;
  bool map_device_memory_ = true;

  std::atomic<VkDeviceSize> allocated_bytes_{0};
  std::atomic<VkDeviceSize> peak_allocated_bytes_{0};
  std::atomic<VkDeviceSize> memory_limit_{0};
  mutable std::mutex limit_mutex_;
  std::string limit_reason_;

  mutable std::mutex messages_mutex_;
  std::vector<std::string> validation_messages_;
};

// Holds a Context to a device-memory limit while it lives, then restores
// the limit there was before.
class ScopedMemoryLimit {
 public:
  ScopedMemoryLimit(Context& context, VkDeviceSize bytes, std::string reason);
  ~ScopedMemoryLimit();
  ScopedMemoryLimit(const ScopedMemoryLimit&) = delete;
  ScopedMemoryLimit& operator=(const ScopedMemoryLimit&) = delete;

 private:
  Context& context_;
  VkDeviceSize previous_bytes_;
  std::string previous_reason_;
};

// Every physical device the loader reports, with whether semfuse can use it.
std::vector<PhysicalDeviceSummary> list_physical_devices();

}  // namespace semfuse::engine::vk
