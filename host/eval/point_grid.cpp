#include "host/eval/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace semfuse::host {

namespace {

constexpr uint64_t kEmpty = std::numeric_limits<uint64_t>::max();
// Below this many points per occupied cell a query's 27 cells are cheap.
constexpr double kTargetPointsPerCell = 6.0;
// The cell edge never drops below the bound over this, so a far query walks
// a bounded number of shells.
constexpr double kMinCellFraction = 1.0 / 8.0;

uint64_t mix(uint64_t key) {
  key ^= key >> 33;
  key *= 0xff51afd7ed558ccdULL;
  key ^= key >> 33;
  return key;
}

}  // namespace

PointGrid::PointGrid(std::span<const float> positions, double max_distance)
    : positions_(positions), max_distance_(max_distance) {
  if (!(max_distance > 0.0) || !std::isfinite(max_distance)) {
    throw std::invalid_argument("PointGrid: the distance bound must be positive and finite, not " +
                                std::to_string(max_distance));
  }
  if (positions.size() % 3 != 0) throw std::invalid_argument("PointGrid: positions must hold 3 floats per point");
  if (point_count() >= std::numeric_limits<uint32_t>::max()) {
    throw std::invalid_argument("PointGrid: more than 2^32 - 1 points");
  }
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!std::isfinite(positions[i])) {
      throw std::invalid_argument("PointGrid: point " + std::to_string(i / 3) + " has a non-finite coordinate");
    }
  }
  if (point_count() == 0) return;
  build(max_distance);
  // Surfaces fill cells as the square of the edge: one resize from the
  // measured density lands near the target in a single rebuild.
  const double per_cell = static_cast<double>(point_count()) / static_cast<double>(cell_count());
  if (per_cell > 2.0 * kTargetPointsPerCell) {
    const double smaller = cell_ * std::sqrt(kTargetPointsPerCell / per_cell);
    build(std::max(smaller, max_distance * kMinCellFraction));
  }
}

PointGrid::Cell PointGrid::cell_of(double x, double y, double z) const {
  return {static_cast<int64_t>(std::floor((x - origin_[0]) / cell_)),
          static_cast<int64_t>(std::floor((y - origin_[1]) / cell_)),
          static_cast<int64_t>(std::floor((z - origin_[2]) / cell_))};
}

uint64_t PointGrid::key_of(const Cell& c) const {
  return static_cast<uint64_t>(c.x) +
         static_cast<uint64_t>(extent_[0]) * (static_cast<uint64_t>(c.y) + static_cast<uint64_t>(extent_[1]) *
                                                                             static_cast<uint64_t>(c.z));
}

void PointGrid::build(double cell) {
  const size_t n = point_count();
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = positions_[a];
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], static_cast<double>(positions_[3 * i + a]));
      hi[a] = std::max(hi[a], static_cast<double>(positions_[3 * i + a]));
    }
  }
  // Cells per axis must multiply to a key that fits: grow the cell for
  // point sets that are huge compared with the bound (never the case for a
  // room, but a stray far point must not overflow the keys).
  for (;;) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) cells *= std::floor((hi[a] - lo[a]) / cell) + 1.0;
    if (cells < 0x1p60) break;
    cell *= 2.0;
  }
  cell_ = cell;
  for (int a = 0; a < 3; ++a) {
    origin_[a] = lo[a];
    extent_[a] = static_cast<int64_t>(std::floor((hi[a] - lo[a]) / cell)) + 1;
  }

  std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
  for (size_t i = 0; i < n; ++i) {
    Cell c = cell_of(positions_[3 * i], positions_[3 * i + 1], positions_[3 * i + 2]);
    // Rounding can put the largest coordinate one past the last cell.
    c.x = std::min(c.x, extent_[0] - 1);
    c.y = std::min(c.y, extent_[1] - 1);
    c.z = std::min(c.z, extent_[2] - 1);
    keyed[i] = {key_of(c), static_cast<uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());

  sorted_points_.resize(n);
  cell_starts_.clear();
  std::vector<uint64_t> cell_keys;
  for (size_t i = 0; i < n; ++i) {
    if (i == 0 || keyed[i].first != keyed[i - 1].first) {
      cell_starts_.push_back(static_cast<uint32_t>(i));
      cell_keys.push_back(keyed[i].first);
    }
    sorted_points_[i] = keyed[i].second;
  }
  cell_starts_.push_back(static_cast<uint32_t>(n));

  size_t capacity = 16;
  while (capacity < 2 * cell_keys.size()) capacity *= 2;
  table_keys_.assign(capacity, kEmpty);
  table_cells_.assign(capacity, 0);
  table_mask_ = capacity - 1;
  for (size_t c = 0; c < cell_keys.size(); ++c) {
    uint64_t slot = mix(cell_keys[c]) & table_mask_;
    while (table_keys_[slot] != kEmpty) slot = (slot + 1) & table_mask_;
    table_keys_[slot] = cell_keys[c];
    table_cells_[slot] = static_cast<uint32_t>(c);
  }
}

int64_t PointGrid::find_cell(uint64_t key) const {
  uint64_t slot = mix(key) & table_mask_;
  // The table is at most half full, so a free slot ends every probe run.
  while (table_keys_[slot] != kEmpty) {
    if (table_keys_[slot] == key) return table_cells_[slot];
    slot = (slot + 1) & table_mask_;
  }
  return -1;
}

std::optional<NearestPoint> PointGrid::nearest(float x, float y, float z) const {
  if (point_count() == 0) return std::nullopt;
  const double q[3] = {x, y, z};
  // Far from every point's bounding box: nothing to walk.
  double outside2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double below = origin_[a] - q[a];
    const double above = q[a] - (origin_[a] + static_cast<double>(extent_[a]) * cell_);
    const double d = std::max({below, above, 0.0});
    outside2 += d * d;
  }
  const double bound2 = max_distance_ * max_distance_;
  if (outside2 > bound2) return std::nullopt;
  const Cell centre = cell_of(x, y, z);
  // How far the query sits from its own cell's nearest face: every cell of
  // shell r >= 1 is at least (r - 1) edges plus this far away.
  double margin = cell_;
  for (int a = 0; a < 3; ++a) {
    const double f = q[a] - origin_[a] - static_cast<double>(a == 0 ? centre.x : a == 1 ? centre.y : centre.z) * cell_;
    margin = std::min({margin, f, cell_ - f});
  }
  margin = std::max(margin, 0.0);
  double best2 = std::numeric_limits<double>::infinity();
  uint32_t best = 0;

  auto visit = [&](int64_t cx, int64_t cy, int64_t cz) {
    if (cx < 0 || cy < 0 || cz < 0 || cx >= extent_[0] || cy >= extent_[1] || cz >= extent_[2]) return;
    const int64_t cell = find_cell(key_of({cx, cy, cz}));
    if (cell < 0) return;
    for (uint32_t k = cell_starts_[cell]; k < cell_starts_[cell + 1]; ++k) {
      const uint32_t p = sorted_points_[k];
      const double dx = static_cast<double>(positions_[3 * p]) - x;
      const double dy = static_cast<double>(positions_[3 * p + 1]) - y;
      const double dz = static_cast<double>(positions_[3 * p + 2]) - z;
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 > bound2) continue;
      if (d2 < best2 || (d2 == best2 && p < best)) {
        best2 = d2;
        best = p;
      }
    }
  };

  // Stop at the first shell (Chebyshev distance r from the query's cell)
  // whose nearest possible point is past both the bound and the best
  // distance found; equal distances are still visited, for the lowest-index rule.
  for (int64_t r = 0;; ++r) {
    // (Less a nanometre: a point's cell comes from a rounded division.)
    const double gap = r == 0 ? 0.0 : std::max(0.0, static_cast<double>(r - 1) * cell_ + margin - 1e-9);
    if (gap * gap > bound2 || gap * gap > best2) break;
    for (int64_t dz = -r; dz <= r; ++dz) {
      for (int64_t dy = -r; dy <= r; ++dy) {
        if (std::abs(dz) == r || std::abs(dy) == r) {
          for (int64_t dx = -r; dx <= r; ++dx) visit(centre.x + dx, centre.y + dy, centre.z + dz);
        } else {
          visit(centre.x - r, centre.y + dy, centre.z + dz);
          if (r > 0) visit(centre.x + r, centre.y + dy, centre.z + dz);
        }
      }
    }
  }
  if (!std::isfinite(best2)) return std::nullopt;
  return NearestPoint{best, std::sqrt(best2)};
}

}  // namespace semfuse::host
