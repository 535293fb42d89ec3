#include "host/synth/floor_plan.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <stdexcept>
#include <utility>

namespace semfuse::host::synth {

using Eigen::Vector2d;

namespace {

// NYU40 ids of the room's shell, which stands on nothing one could walk into.
bool is_shell(uint16_t nyu40) { return nyu40 == 1 || nyu40 == 2 || nyu40 == 22; }

}  // namespace

FloorPlan::FloorPlan(const SynthRoom& room, double clearance, double cell) : cell_(cell) {
  if (!(cell > 0.0) || !(clearance >= 0.0)) throw std::invalid_argument("floor plan: cell and clearance must be positive");
  cols_ = std::max(1, static_cast<int>(std::floor(room.size.x() / cell)));
  rows_ = std::max(1, static_cast<int>(std::floor(room.size.y() / cell)));
  free_.assign(static_cast<size_t>(cols_) * rows_, 0);
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const Vector2d p = centre(r * cols_ + c);
      bool ok = p.x() >= clearance && p.y() >= clearance && p.x() <= room.size.x() - clearance &&
                p.y() <= room.size.y() - clearance;
      for (const SynthObject& o : room.objects) {
        if (!ok) break;
        if (is_shell(o.nyu40_id)) continue;
        const double dx = std::max({0.0, o.bounds.min().x() - p.x(), p.x() - o.bounds.max().x()});
        const double dy = std::max({0.0, o.bounds.min().y() - p.y(), p.y() - o.bounds.max().y()});
        ok = dx * dx + dy * dy >= clearance * clearance;
      }
      free_[static_cast<size_t>(r) * cols_ + c] = ok ? 1 : 0;
    }
  }
  // Keep the largest 4-connected region (the first found on ties, in row order).
  std::vector<int> region(free_.size(), -1);
  int best = -1;
  size_t best_size = 0;
  for (int start = 0; start < static_cast<int>(free_.size()); ++start) {
    if (!free_[start] || region[start] >= 0) continue;
    size_t size = 0;
    std::vector<int> stack{start};
    region[start] = start;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++size;
      const int r = i / cols_, c = i % cols_;
      const int next[4][2] = {{r - 1, c}, {r + 1, c}, {r, c - 1}, {r, c + 1}};
      for (const auto& n : next) {
        if (n[0] < 0 || n[1] < 0 || n[0] >= rows_ || n[1] >= cols_) continue;
        const int j = n[0] * cols_ + n[1];
        if (free_[j] && region[j] < 0) {
          region[j] = start;
          stack.push_back(j);
        }
      }
    }
    if (size > best_size) {
      best_size = size;
      best = start;
    }
  }
  for (size_t i = 0; i < free_.size(); ++i) free_[i] = free_[i] && region[i] == best ? 1 : 0;
  if (best_size == 0) throw std::runtime_error("floor plan: the room has no free floor to walk on");
}

Vector2d FloorPlan::centre(int index) const {
  return {(index % cols_ + 0.5) * cell_, (index / cols_ + 0.5) * cell_};
}

int FloorPlan::index_of(const Vector2d& p) const {
  const int c = static_cast<int>(std::floor(p.x() / cell_)), r = static_cast<int>(std::floor(p.y() / cell_));
  if (c < 0 || r < 0 || c >= cols_ || r >= rows_) return -1;
  return r * cols_ + c;
}

bool FloorPlan::is_free(const Vector2d& p) const {
  const int i = index_of(p);
  return i >= 0 && free_[i];
}

std::vector<Vector2d> FloorPlan::free_cells() const {
  std::vector<Vector2d> cells;
  for (int i = 0; i < static_cast<int>(free_.size()); ++i) {
    if (free_[i]) cells.push_back(centre(i));
  }
  return cells;
}

size_t FloorPlan::free_cell_count() const { return static_cast<size_t>(std::count(free_.begin(), free_.end(), 1)); }

void FloorPlan::shortest_ways(int source, std::vector<double>& distance, std::vector<int>& previous) const {
  distance.assign(free_.size(), -1.0);
  previous.assign(free_.size(), -1);
  // Dijkstra; ties between equal distances go to the lower cell index, so
  // the way found never depends on the heap's internals.
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  distance[source] = 0.0;
  open.push({0.0, source});
  const double diagonal = std::sqrt(2.0) * cell_;
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > distance[i]) continue;
    const int r = i / cols_, c = i % cols_;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const int nr = r + dr, nc = c + dc;
        if (nr < 0 || nc < 0 || nr >= rows_ || nc >= cols_) continue;
        const int j = nr * cols_ + nc;
        if (!free_[j]) continue;
        // A diagonal step needs both cells beside it free: no corner cutting.
        if (dr != 0 && dc != 0 && (!free_[r * cols_ + nc] || !free_[nr * cols_ + c])) continue;
        const double nd = d + (dr != 0 && dc != 0 ? diagonal : cell_);
        if (distance[j] < 0.0 || nd < distance[j] - 1e-12) {
          distance[j] = nd;
          previous[j] = i;
          open.push({nd, j});
        }
      }
    }
  }
}

std::vector<Vector2d> FloorPlan::walk(const Vector2d& from, const Vector2d& to) const {
  const int a = index_of(from), b = index_of(to);
  if (a < 0 || b < 0 || !free_[a] || !free_[b]) throw std::invalid_argument("floor plan: a walk must start and end on free floor");
  std::vector<double> distance;
  std::vector<int> previous;
  shortest_ways(a, distance, previous);
  std::vector<Vector2d> way;
  for (int i = b; i >= 0; i = previous[i]) way.push_back(centre(i));
  std::reverse(way.begin(), way.end());
  return way;
}

std::vector<double> FloorPlan::walk_lengths(const Vector2d& from, const std::vector<Vector2d>& to) const {
  const int a = index_of(from);
  if (a < 0 || !free_[a]) throw std::invalid_argument("floor plan: a walk must start and end on free floor");
  std::vector<double> distance;
  std::vector<int> previous;
  shortest_ways(a, distance, previous);
  std::vector<double> lengths;
  lengths.reserve(to.size());
  for (const Vector2d& p : to) {
    const int b = index_of(p);
    if (b < 0 || !free_[b]) throw std::invalid_argument("floor plan: a walk must start and end on free floor");
    lengths.push_back(distance[b]);
  }
  return lengths;
}

}  // namespace semfuse::host::synth
