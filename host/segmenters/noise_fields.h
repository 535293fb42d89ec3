#pragma once
// Seeded, stateless randomness for the simulated segmenter: a hash of any
// tuple of integers to a uniform number (so a draw depends only on what it
// is for: seed, frame, object, ... and never on how many draws came before),
// and a field of irregular cells over an image (the nearest of one jittered
// point per grid square, like superpixels), each with its own uniform
// values: errors drawn per cell come in patches the size of a cell, as a
// real network's do, rather than as per-pixel salt and pepper.

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

namespace semfuse::host {

// SplitMix64's finaliser over the words in turn.
uint64_t hash_words(std::initializer_list<uint64_t> words);
// Uniform in [0, 1), 53 bits.
double hash_uniform(std::initializer_list<uint64_t> words);

class CellField {
 public:
  // Cells about `cell_size` pixels across over a width x height image.
  CellField(uint64_t key, uint32_t width, uint32_t height, double cell_size);
  uint32_t cell_of(size_t pixel) const { return cell_of_pixel_[pixel]; }
  size_t cell_count() const { return cell_count_; }
  // The cell's own uniform number for `salt`.
  double value(uint32_t cell, uint64_t salt) const { return hash_uniform({key_, cell, salt}); }
  // value(c, salt) for every cell c, to look up per pixel.
  std::vector<double> values(uint64_t salt) const;

 private:
  uint64_t key_;
  size_t cell_count_ = 0;
  std::vector<uint32_t> cell_of_pixel_;
};

}  // namespace semfuse::host
