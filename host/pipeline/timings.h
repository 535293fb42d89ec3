#pragma once
// Named series of per-frame times (milliseconds), summarised as median, extremes and
// total for reports. A stage is timed with scope() (engine/util/stopwatch.h
// underneath), or added as a figure measured elsewhere (the GPU's timestamps).

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/util/stopwatch.h"

namespace semfuse::host {

class Timings {
 public:
  // Adds the time from its construction to its end of scope to `stage`:
  //   { const auto timed = timings.scope("write"); write(...); }
  class Scope {
   public:
    Scope(Timings& timings, std::string stage) : timings_(timings), stage_(std::move(stage)) {}
    ~Scope() { timings_.add(stage_, clock_.elapsed_ms()); }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;

   private:
    Timings& timings_;
    std::string stage_;
    engine::Stopwatch clock_;
  };

  [[nodiscard]] Scope scope(std::string stage) { return Scope(*this, std::move(stage)); }
  void add(const std::string& stage, double ms) { series_[stage].push_back(ms); }
  double total(const std::string& stage) const;
  double median(const std::string& stage) const;
  size_t count(const std::string& stage) const;
  // {"stage": {"median": .., "min": .., "max": .., "total": .., "count": ..}, ...}
  nlohmann::json to_json() const;

 private:
  std::map<std::string, std::vector<double>> series_;
};

}  // namespace semfuse::host
