#include "host/eval/label_transfer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "host/eval/point_grid.h"

namespace semfuse::host {

LabelTransfer transfer_nearest_labels(std::span<const float> targets, const LabelledPoints& source,
                                      double max_distance) {
  if (targets.size() % 3 != 0) throw std::invalid_argument("transfer_nearest_labels: 3 floats per target vertex");
  if (targets.size() / 3 >= std::numeric_limits<uint32_t>::max()) {
    throw std::invalid_argument("transfer_nearest_labels: more than 2^32 - 1 target vertices");
  }
  for (size_t i = 0; i < targets.size(); ++i) {
    if (!std::isfinite(targets[i])) {
      throw std::invalid_argument("transfer_nearest_labels: target vertex " + std::to_string(i / 3) +
                                  " has a non-finite coordinate");
    }
  }
  const PointGrid grid(source.positions, max_distance);  // checks the bound either way
  LabelTransfer out;
  out.max_distance = max_distance;
  const size_t n = targets.size() / 3;
  if (source.positions.size() == targets.size() &&
      std::memcmp(source.positions.data(), targets.data(), targets.size() * sizeof(float)) == 0) {
    out.labels = source.labels;
    out.matched = n;
    out.same_vertices = true;
    return out;
  }
  out.labels.assign(n, 0);
  // Queries in cell order, so neighbouring queries read the same cells: on
  // a million shuffled vertices this is three times faster than file order.
  std::vector<std::pair<uint64_t, uint32_t>> order(n);
  const double cell = grid.cell_size() > 0 ? grid.cell_size() : max_distance;
  for (size_t v = 0; v < n; ++v) {
    uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      // Wrapping is harmless here: the key only orders the work.
      const auto c = static_cast<int64_t>(std::floor(static_cast<double>(targets[3 * v + a]) / cell));
      key = (key << 21) | (static_cast<uint64_t>(c) & 0x1fffff);
    }
    order[v] = {key, static_cast<uint32_t>(v)};
  }
  std::sort(order.begin(), order.end());
  double distance_sum = 0.0;
  for (const auto& [key, v] : order) {
    const auto hit = grid.nearest(targets[3 * v], targets[3 * v + 1], targets[3 * v + 2]);
    if (!hit) continue;
    out.labels[v] = source.labels[hit->index];
    ++out.matched;
    distance_sum += hit->distance;
  }
  out.mean_distance = out.matched == 0 ? 0.0 : distance_sum / static_cast<double>(out.matched);
  return out;
}

}  // namespace semfuse::host
