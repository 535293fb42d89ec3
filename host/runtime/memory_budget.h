#pragma once
// A run's memory budget, `--max-memory`: the most memory its data may take,
// on the device and on the host together, and the check that holds each
// part to it before the memory is taken. docs/design.md ("Memory budget")
// has the model: the parts (frames in flight and the volume while fusing;
// the mesh, the CRF's host arrays and its device buffers while refining),
// when each is checked, and what stays outside.
//
// The default is 3/4 of the device's largest device-local heap. On a CPU
// device (lavapipe) device memory is host memory, and the heap lavapipe
// reports is a fixed 2 GiB that says nothing of the machine, so there the
// default is 3/4 of the host's physical memory (or of its cgroup's limit).

#include <cstdint>
#include <stdexcept>
#include <string>

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host {

// A part of a run that does not fit its budget; the message names the part,
// its size, the budget and what to change.
class MemoryBudgetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The host's physical memory, or its cgroup's memory limit where that is
// lower; 0 when neither can be read.
uint64_t physical_memory_bytes();

class MemoryBudget {
 public:
  // `max_memory_bytes` from --max-memory, 0 for the default of `context`'s
  // device (see above).
  static MemoryBudget for_device(const engine::vk::Context& context, uint64_t max_memory_bytes);
  // `source` says where the figure came from, e.g. "--max-memory 2G".
  MemoryBudget(uint64_t bytes, std::string source);

  uint64_t bytes() const { return bytes_; }
  // "1536.0 MiB (--max-memory 1.5G)": the figure and where it came from.
  std::string describe() const;

  // Throws MemoryBudgetError when `bytes` (of `part`, sized as `detail`
  // says) exceed the `available` bytes the budget leaves it:
  //   "<part> needs 52.3 MiB (<detail>), over the 20.0 MiB the memory budget
  //    leaves it (--max-memory 20M); <remedy>"
  // With `available` the whole budget the message says "over the memory
  // budget of ...".
  void require(const std::string& part, uint64_t bytes, const std::string& detail, uint64_t available,
               const std::string& remedy) const;
  void require(const std::string& part, uint64_t bytes, const std::string& detail, const std::string& remedy) const {
    require(part, bytes, detail, bytes_, remedy);
  }

 private:
  uint64_t bytes_;
  std::string source_;
};

}  // namespace semfuse::host
