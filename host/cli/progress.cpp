#include "host/cli/progress.h"

#include <unistd.h>

#include <cstdio>
#include <utility>

namespace semfuse::host {

Progress::Progress(std::string what, bool quiet, std::string unit, std::string rate)
    : what_(std::move(what)),
      quiet_(quiet),
      unit_(std::move(unit)),
      rate_(std::move(rate)),
      terminal_(isatty(STDERR_FILENO) != 0) {}

void Progress::update(size_t done, size_t total) {
  if (quiet_ || total == 0) return;
  const double now_ms = since_start_.elapsed_ms();
  const double seconds = now_ms / 1000.0;
  const double rate = seconds > 0 ? done / seconds : 0.0;
  const double eta = rate > 0 ? (total - done) / rate : 0.0;
  if (terminal_) {
    if (done != total && now_ms - last_print_ms_ < 200.0) return;
    std::fprintf(stderr, "\r%s %zu/%zu %s  %.1f %s  ETA %.0f s   ", what_.c_str(), done, total, unit_.c_str(), rate,
                 rate_.c_str(), eta);
    printed_ = true;
  } else {
    const size_t decile = done * 10 / total;
    if (decile == last_decile_ && done != total) return;
    if (decile == last_decile_ && printed_) return;
    std::fprintf(stderr, "%s %zu/%zu %s (%.1f %s, ETA %.0f s)\n", what_.c_str(), done, total, unit_.c_str(), rate,
                 rate_.c_str(), eta);
    last_decile_ = decile;
    printed_ = true;
  }
  last_print_ms_ = now_ms;
}

void Progress::finish() {
  if (!quiet_ && terminal_ && printed_) std::fprintf(stderr, "\n");
}

}  // namespace semfuse::host
