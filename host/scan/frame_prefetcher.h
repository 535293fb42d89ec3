#pragma once
// Decodes frames on worker threads ahead of the consumer, in order, with at
// most `depth` frames decoded and waiting, so a scan's frame rate is set by
// the slower of decoding and fusion rather than by their sum. A decode error
// is re-thrown to the consumer at that frame. With no threads, next()
// decodes in the caller, so nothing runs beside the GPU work (for timing).
// A thread that cannot be started is a std::runtime_error saying so, with
// the threads already started stopped first.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "host/scan/scan_source.h"

namespace semfuse::host {

class FramePrefetcher {
 public:
  FramePrefetcher(const ScanSource& source, std::vector<size_t> positions, unsigned threads, size_t depth);
  ~FramePrefetcher();
  FramePrefetcher(const FramePrefetcher&) = delete;
  FramePrefetcher& operator=(const FramePrefetcher&) = delete;

  // The next frame in order, or nothing at the end. Sets *wait_ms to the
  // time spent waiting for it.
  std::optional<Frame> next(double* wait_ms = nullptr);

 private:
  void work();
  // Tells the workers to stop and joins them.
  void stop_workers();

  const ScanSource& source_;
  std::vector<size_t> positions_;
  size_t depth_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable room_;
  size_t next_to_decode_ = 0;
  size_t next_to_hand_out_ = 0;
  std::map<size_t, Frame> decoded_;
  std::map<size_t, std::exception_ptr> failed_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace semfuse::host
