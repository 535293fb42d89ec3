#pragma once
// Wall-clock time in milliseconds, the one way semfuse times its work for
// reports, logs and benchmarks: a Stopwatch says how long since it started,
// a ScopedTimer puts the time of its scope into a double when it goes out of
// scope. Both read the steady clock, which never runs backwards. Header-only,
// so the portable benchmarks (the C library and the Vulkan loader only) and
// the host (host/pipeline/timings.h: Timings::scope) use it too.

#include <chrono>

namespace semfuse::engine {

class Stopwatch {
 public:
  using Clock = std::chrono::steady_clock;

  Stopwatch() : start_(Clock::now()) {}
  // A stopwatch that started at `start` (a mark taken earlier).
  explicit Stopwatch(Clock::time_point start) : start_(start) {}

  Clock::time_point started() const { return start_; }
  double elapsed_ms() const { return ms_until(Clock::now()); }
  // From the start to `mark`; negative when `mark` came first.
  double ms_until(Clock::time_point mark) const {
    return std::chrono::duration<double, std::milli>(mark - start_).count();
  }
  void restart() { start_ = Clock::now(); }

 private:
  Clock::time_point start_;
};

// Adds (or stores) the milliseconds between its construction and its end of
// scope into `target`, which must outlive it. Not for a member of a value a
// function returns: the copy may be made before the timer ends; a Stopwatch
// read before the return is the way there.
class ScopedTimer {
 public:
  enum class Mode { add, store };

  explicit ScopedTimer(double& target, Mode mode = Mode::add) : target_(target), mode_(mode) {}
  ~ScopedTimer() {
    const double ms = clock_.elapsed_ms();
    if (mode_ == Mode::add) {
      target_ += ms;
    } else {
      target_ = ms;
    }
  }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& target_;
  Mode mode_;
  Stopwatch clock_;
};

}  // namespace semfuse::engine
