#pragma once
// Progress of long work on stderr: a live line (done/total, rate, ETA) on a
// terminal, a plain line every 10% otherwise, nothing with --quiet. Counts
// frames unless told another unit.

#include <string>

#include "engine/util/stopwatch.h"

namespace semfuse::host {

class Progress {
 public:
  // `unit` names what is counted, `rate` its rate ("frames", "fps").
  Progress(std::string what, bool quiet, std::string unit = "frames", std::string rate = "fps");
  void update(size_t done, size_t total);
  void finish();

 private:
  std::string what_;
  bool quiet_;
  std::string unit_, rate_;
  bool terminal_;
  engine::Stopwatch since_start_;
  double last_print_ms_ = 0.0;  // since the start
  size_t last_decile_ = 0;
  bool printed_ = false;
};

}  // namespace semfuse::host
