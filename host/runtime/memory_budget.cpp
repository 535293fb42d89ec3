#include "host/runtime/memory_budget.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>

#include "engine/vk/context.h"
#include "engine/vk/error.h"

namespace semfuse::host {
namespace {

// A cgroup's limit file: a byte count, or "max" (none) for cgroup v2; v1
// writes a huge number for none, which the min() below then ignores.
uint64_t cgroup_limit(const char* path) {
  std::ifstream in(path);
  std::string text;
  if (!(in >> text) || text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return 0;
  try {
    return std::stoull(text);
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  uint64_t bytes = pages > 0 && page > 0 ? uint64_t(pages) * uint64_t(page) : 0;
  for (const char* path : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
    const uint64_t limit = cgroup_limit(path);
    if (limit > 0) bytes = bytes == 0 ? limit : std::min(bytes, limit);
  }
  return bytes;
}

MemoryBudget MemoryBudget::for_device(const engine::vk::Context& context, uint64_t max_memory_bytes) {
  if (max_memory_bytes > 0) return MemoryBudget(max_memory_bytes, "--max-memory");
  if (context.is_cpu_device()) {
    if (const uint64_t physical = physical_memory_bytes(); physical > 0) {
      return MemoryBudget(physical / 4 * 3, "the default: 3/4 of the host's memory, which this CPU device uses");
    }
  }
  return MemoryBudget(context.limits().device_local_heap_bytes / 4 * 3, "the default: 3/4 of the device's memory");
}

MemoryBudget::MemoryBudget(uint64_t bytes, std::string source) : bytes_(bytes), source_(std::move(source)) {}

std::string MemoryBudget::describe() const { return engine::vk::mib_text(bytes_) + " (" + source_ + ")"; }

void MemoryBudget::require(const std::string& part, uint64_t bytes, const std::string& detail, uint64_t available,
                           const std::string& remedy) const {
  if (bytes <= available) return;
  const std::string over = available == bytes_ ? "over the memory budget of " + describe()
                                               : "over the " + engine::vk::mib_text(available) +
                                                     " the memory budget of " + describe() + " leaves it";
  throw MemoryBudgetError(part + " needs " + engine::vk::mib_text(bytes) + (detail.empty() ? "" : " (" + detail + ")") +
                          ", " + over + "; " + remedy);
}

}  // namespace semfuse::host
