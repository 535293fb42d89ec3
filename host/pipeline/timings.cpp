#include "host/pipeline/timings.h"

#include <algorithm>
#include <numeric>

namespace semfuse::host {

double Timings::total(const std::string& stage) const {
  auto it = series_.find(stage);
  return it == series_.end() ? 0.0 : std::accumulate(it->second.begin(), it->second.end(), 0.0);
}

double Timings::median(const std::string& stage) const {
  auto it = series_.find(stage);
  if (it == series_.end() || it->second.empty()) return 0.0;
  std::vector<double> v = it->second;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  if (v.size() % 2) return v[mid];
  const double upper = v[mid];
  std::nth_element(v.begin(), v.begin() + mid - 1, v.end());
  return 0.5 * (upper + v[mid - 1]);
}

size_t Timings::count(const std::string& stage) const {
  auto it = series_.find(stage);
  return it == series_.end() ? 0 : it->second.size();
}

nlohmann::json Timings::to_json() const {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [stage, values] : series_) {
    const auto [lowest, highest] = std::minmax_element(values.begin(), values.end());
    out[stage] = {{"median", median(stage)},
                  {"min", values.empty() ? 0.0 : *lowest},
                  {"max", values.empty() ? 0.0 : *highest},
                  {"total", total(stage)},
                  {"count", values.size()}};
  }
  return out;
}

}  // namespace semfuse::host
