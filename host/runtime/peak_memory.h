#pragma once
// The process's peak memory, as report.json gives it.
#include <cstdint>
#include <nlohmann/json.hpp>

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host {

// Peak resident host memory of this process so far (getrusage ru_maxrss).
// On a CPU device (lavapipe) device memory is host memory and counts here too.
uint64_t peak_host_bytes();

// {"peak_host_bytes": ..., "peak_device_bytes": ...}: the process's peak host
// memory and the most device memory `context` held at once.
nlohmann::json peak_memory_report(const engine::vk::Context& context);

}  // namespace semfuse::host
