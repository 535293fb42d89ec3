#pragma once
// Which class a 2D segmenter predicts for a region whose true class is g:
// row g of a confusion matrix over the run's ClassSet, P(predicted | true),
// each row summing to one. The simulated segmenter draws its object-level
// confusions from the full row (so the diagonal is each class's chance of
// being recognised) and every other error from the row without its diagonal
// (what the class is mistaken for).
//
// The built-in matrix (for nyu40-id class sets) holds plausible confusions
// of indoor-scene networks: chair/sofa, table/desk, cabinet/counter,
// wall/picture/window/door, curtain/window, and so on; the rest of a row's
// error is spread evenly. A file gives `true_id predicted_id weight` per
// line (ClassSet ids, '#' starts a comment), e.g. the counts of a real
// network's confusion matrix; rows are normalised, and a class with no row
// in the file is always recognised.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "host/semantics/class_set.h"

namespace semfuse::host {

class ConfusionMatrix {
 public:
  // The built-in matrix over `classes` (nyu40 ids for its named pairs; any
  // other class gets a default accuracy and even errors).
  static ConfusionMatrix built_in(const ClassSet& classes);
  // Throws ScanError naming the file and line: a malformed line, an id not
  // in the set, a negative or non-finite weight, or a row of zero weight.
  static ConfusionMatrix from_file(const std::filesystem::path& path, const ClassSet& classes);
  // Rows of weights (size x size, true class major); normalised here.
  // Throws std::invalid_argument for a row of zero weight or a bad size.
  ConfusionMatrix(size_t size, std::vector<double> weights);

  size_t size() const { return size_; }
  double probability(size_t truth, size_t predicted) const { return p_[truth * size_ + predicted]; }
  // P(predicted | truth, a mistake): the row without its diagonal, normalised.
  double mistake_probability(size_t truth, size_t predicted) const { return mistake_[truth * size_ + predicted]; }
  // A class drawn from row `truth` with a uniform number u in [0, 1).
  uint32_t draw(size_t truth, double u) const;
  // A class other than `truth`, drawn from the row without its diagonal
  // (uniform over the others where the row is all diagonal).
  uint32_t draw_mistake(size_t truth, double u) const;

 private:
  size_t size_;
  std::vector<double> p_;        // normalised rows
  std::vector<double> mistake_;  // rows without the diagonal, normalised
};

}  // namespace semfuse::host
