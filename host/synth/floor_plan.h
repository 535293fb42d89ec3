#pragma once
// Where someone scanning a synthetic room can walk: the room's floor on a
// grid, less a clearance along the walls and around every object's
// footprint (furniture, door, curtains: everything but walls, floor and
// ceiling), kept to its largest connected region so that every free cell can
// be walked to from every other. walk() finds the shortest way between two
// free cells without crossing anything. camera_path.h walks it.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "host/synth/room_generator.h"

namespace semfuse::host::synth {

class FloorPlan {
 public:
  // `clearance`: metres kept from walls and footprints; `cell`: grid pitch.
  explicit FloorPlan(const SynthRoom& room, double clearance = 0.35, double cell = 0.1);

  // True when `p` (x, y on the floor) lies in a free cell.
  bool is_free(const Eigen::Vector2d& p) const;
  // Centres of the free cells, row by row.
  std::vector<Eigen::Vector2d> free_cells() const;
  size_t free_cell_count() const;
  // The shortest 8-connected way between the cells of `from` and `to` (both
  // free), as cell centres from `from`'s to `to`'s; its length in metres.
  std::vector<Eigen::Vector2d> walk(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const;
  // The lengths of the shortest walks from `from` to each of `to` (all free).
  std::vector<double> walk_lengths(const Eigen::Vector2d& from, const std::vector<Eigen::Vector2d>& to) const;

  double cell() const { return cell_; }

 private:
  int index_of(const Eigen::Vector2d& p) const;  // -1 outside the grid
  Eigen::Vector2d centre(int index) const;
  // Distances (metres) from `source` to every cell over free cells, and each
  // cell's predecessor on its shortest way; -1 where unreachable.
  void shortest_ways(int source, std::vector<double>& distance, std::vector<int>& previous) const;

  double cell_;
  int cols_ = 0, rows_ = 0;
  std::vector<uint8_t> free_;  // cols_ * rows_, row-major from (0, 0)
};

}  // namespace semfuse::host::synth
