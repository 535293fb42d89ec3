#include "host/scan/frame_prefetcher.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <system_error>

#include "engine/util/stopwatch.h"

namespace semfuse::host {

FramePrefetcher::FramePrefetcher(const ScanSource& source, std::vector<size_t> positions, unsigned threads,
                                 size_t depth)
    : source_(source), positions_(std::move(positions)), depth_(std::max<size_t>(1, depth)) {
  workers_.reserve(threads);
  for (unsigned i = 0; i < threads; ++i) {
    try {
      workers_.emplace_back([this] { work(); });
    } catch (const std::system_error& e) {
      // The destructor does not run for a constructor that throws, and a
      // started thread left joinable would end the program (std::terminate).
      stop_workers();
      throw std::runtime_error("cannot start frame decoding thread " + std::to_string(i + 1) + " of " +
                               std::to_string(threads) + " (" + e.what() +
                               "): the system gives no more threads; decode with fewer (--decode-threads)");
    }
  }
}

FramePrefetcher::~FramePrefetcher() { stop_workers(); }

void FramePrefetcher::stop_workers() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  room_.notify_all();
  ready_.notify_all();
  for (auto& t : workers_) t.join();
}

void FramePrefetcher::work() {
  for (;;) {
    size_t k;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      room_.wait(lock, [&] {
        return stopping_ || next_to_decode_ >= positions_.size() || next_to_decode_ < next_to_hand_out_ + depth_;
      });
      if (stopping_ || next_to_decode_ >= positions_.size()) return;
      k = next_to_decode_++;
    }
    try {
      Frame f = source_.read_frame(positions_[k]);
      std::lock_guard<std::mutex> lock(mutex_);
      decoded_.emplace(k, std::move(f));
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      failed_.emplace(k, std::current_exception());
    }
    ready_.notify_all();
  }
}

std::optional<Frame> FramePrefetcher::next(double* wait_ms) {
  const engine::Stopwatch clock;
  if (workers_.empty()) {
    // No workers: decode here, in order, with nothing running beside it.
    if (next_to_hand_out_ >= positions_.size()) return std::nullopt;
    Frame f = source_.read_frame(positions_[next_to_hand_out_++]);
    if (wait_ms) *wait_ms = clock.elapsed_ms();
    return f;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  if (next_to_hand_out_ >= positions_.size()) return std::nullopt;
  const size_t k = next_to_hand_out_;
  ready_.wait(lock, [&] { return decoded_.count(k) || failed_.count(k); });
  if (wait_ms) *wait_ms = clock.elapsed_ms();
  if (auto f = failed_.find(k); f != failed_.end()) std::rethrow_exception(f->second);
  Frame frame = std::move(decoded_.at(k));
  decoded_.erase(k);
  ++next_to_hand_out_;
  lock.unlock();
  room_.notify_all();
  return frame;
}

}  // namespace semfuse::host
