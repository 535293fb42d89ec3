#include "host/runtime/peak_memory.h"

#include <sys/resource.h>

#include "engine/vk/context.h"

namespace semfuse::host {

uint64_t peak_host_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<uint64_t>(usage.ru_maxrss) * 1024;  // Linux reports KiB
}

nlohmann::json peak_memory_report(const engine::vk::Context& context) {
  return {{"peak_host_bytes", peak_host_bytes()}, {"peak_device_bytes", context.peak_allocated_bytes()}};
}

}  // namespace semfuse::host
