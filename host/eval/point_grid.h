#pragma once
// Nearest-point queries within a distance bound, for moving labels from one
// point set (a reconstructed mesh's vertices) onto another (the ground-truth
// mesh's vertices). A uniform grid of cubic cells over the points, stored as
// the points sorted by cell plus an open-addressing table from cell to its
// run of points: built in one sort, queried by walking shells of cells
// outwards from the query's cell until no closer point can remain.
//
// The cell edge starts at the distance bound and, when cells hold many
// points on average, is shrunk once from the measured density (to no less
// than an eighth of the bound), so a generous bound (say 1 m on a dense
// mesh) does not make every query scan thousands of points. Callers that ask in
// spatial order (label_transfer.cpp sorts its queries by cell) get a million
// queries against a million points in under two seconds on one core.
//
// Results are exact (squared distances in double) and deterministic: of
// points at the same distance, the lowest index wins.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace semfuse::host {

struct NearestPoint {
  uint32_t index = 0;     // into the positions the grid was built from
  double distance = 0.0;  // metres
};

class PointGrid {
 public:
  // `positions` holds 3 floats per point (kept by reference: it must outlive
  // the grid). Throws std::invalid_argument for a bound that is not positive
  // and finite, a non-finite position, or more than 2^32 - 1 points.
  PointGrid(std::span<const float> positions, double max_distance);

  // The nearest point at distance <= max_distance (inclusive), if any.
  std::optional<NearestPoint> nearest(float x, float y, float z) const;

  size_t point_count() const { return positions_.size() / 3; }
  size_t cell_count() const { return cell_starts_.empty() ? 0 : cell_starts_.size() - 1; }
  double cell_size() const { return cell_; }
  double max_distance() const { return max_distance_; }

 private:
  struct Cell {
    int64_t x, y, z;
  };
  Cell cell_of(double x, double y, double z) const;
  uint64_t key_of(const Cell& c) const;
  // The index of the cell with `key` in cell_starts_, or -1.
  int64_t find_cell(uint64_t key) const;
  void build(double cell);

  std::span<const float> positions_;
  double max_distance_;
  double cell_ = 0.0;
  double origin_[3] = {0, 0, 0};
  int64_t extent_[3] = {0, 0, 0};        // cells per axis over the points' bounds
  std::vector<uint32_t> sorted_points_;  // point indices grouped by cell, each group ascending
  std::vector<uint32_t> cell_starts_;    // cell i holds sorted_points_[cell_starts_[i] .. cell_starts_[i+1])
  std::vector<uint64_t> table_keys_;     // open addressing, kEmpty where free
  std::vector<uint32_t> table_cells_;
  uint64_t table_mask_ = 0;
};

}  // namespace semfuse::host
