#pragma once
// Named series of per-frame times (milliseconds), summarised as median, extremes and
// total for reports.

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace semfuse::host {

class Timings {
 public:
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
