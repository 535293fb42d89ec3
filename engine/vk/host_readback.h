#pragma once
// A small device-written struct (counters, list headers) the host reads
// after each submission: record() copies it from the device buffer at the
// end of the recorded work, read() returns the copy once the submission has
// finished.

#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"

namespace semfuse::engine::vk {

template <typename T>
class HostReadback {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  HostReadback() = default;
  HostReadback(Context& context, std::string name) : copy_(context, sizeof(T), MemoryUse::Readback, std::move(name)) {}

  // Records the copy of the T at the start of `from`, after the work before it.
  void record(CommandRecorder& rec, const Buffer& from) const {
    rec.barrier();
    rec.copy(from, 0, copy_, 0, sizeof(T));
    rec.host_barrier();
  }
  // The T the last finished submission copied.
  T read() const {
    copy_.invalidate();
    T value;
    std::memcpy(&value, copy_.mapped(), sizeof(T));
    return value;
  }

 private:
  Buffer copy_;
};

}  // namespace semfuse::engine::vk
