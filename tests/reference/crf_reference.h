#pragma once
// CPU twins of engine/crf (seed 002, eq. 5-11):
//
// - exact_gaussian_filter: out_i = sum_{j != i} exp(-|f_i - f_j|^2 / 2) v_j,
//   O(N^2), the ground truth for the permutohedral lattice;
// - PermutohedralLatticeCpu: the lattice of Adams, Baek and Davis (2010)
//   as Kraehenbuehl and Koltun's densecrf builds it (elevate onto the
//   hyperplane, splat barycentrically onto the enclosing simplex, blur with
//   [1/2 1 1/2] along the d + 1 lattice directions, slice), single-threaded,
//   with the same output scale as the GPU lattice (kLatticeGain);
// - brute_force_mean_field: every pair, the three exact kernels, Potts;
// - lattice_mean_field: the same iteration with lattice filters, the
//   densecrf stand-in the CRF benchmark runs against the GPU.
//
// Both mean fields iterate Q <- softmax(-U + sum_k w_k sum_{j != i} k(i, j) Q_j),
// which is Potts mean field (the Potts message 1 - Q_j(l) differs from
// -Q_j(l) by a term independent of l).

#include <cstdint>
#include <vector>

#include "engine/crf/crf_model.h"

namespace semfuse::reference {

// `features`: N x dims (kernel units); `values`: N x channels.
std::vector<float> exact_gaussian_filter(const std::vector<float>& features, uint32_t dims,
                                         const std::vector<float>& values, uint32_t channels);

// Where the CPU mean field's time goes, in milliseconds summed over its
// three lattices and every iteration (the CRF benchmark sets it beside the
// GPU's stage timestamps). The lattice builds: `embed` (elevation, simplex,
// hash inserts) and `neighbors`; per filter call: `splat`, `blur` and
// `slice` (for the semantic kernel, its lookups of other groups' lattice
// points too); `update`: messages and softmax.
struct LatticeMeanFieldTimes {
  double embed_ms = 0;
  double neighbors_ms = 0;
  double splat_ms = 0;
  double blur_ms = 0;
  double slice_ms = 0;
  double update_ms = 0;
};

class PermutohedralLatticeCpu {
 public:
  // `groups` (N entries or empty): points of different groups never
  // interact; each group has a lattice of its own (the semantic kernel's
  // argmax-class groups).
  PermutohedralLatticeCpu(const std::vector<float>& features, uint32_t dims,
                          const std::vector<uint32_t>& groups = {});

  // sum_j k~(i, j) v_j over every j of i's group, i included (k~: the
  // lattice's approximation of the Gaussian).
  // `times`, when given, gets the splat, blur and slice times added.
  std::vector<float> filter(const std::vector<float>& values, uint32_t channels,
                            LatticeMeanFieldTimes* times = nullptr) const;
  // out_i = sum_t weight(i, t) * (filter of group target(i, t))(i): the
  // filtered values of other groups sliced at point i. `targets` and
  // `weights` are per group of point i (CrfModel::semantic_targets).
  std::vector<float> filter_across(const std::vector<float>& values, uint32_t channels,
                                   const std::vector<std::vector<uint32_t>>& targets,
                                   const std::vector<float>& table, uint32_t table_size,
                                   LatticeMeanFieldTimes* times = nullptr) const;

  size_t lattice_points() const { return keys_.size() / (dims_ + 1); }
  // k~(i, i), the lattice's response of point i to itself (with the gain):
  // what the CRF's sum over j != i takes out of filter().
  float self_response(size_t i) const { return self_[i]; }
  // The build's time: embedding and neighbour search.
  double embed_ms() const { return embed_ms_; }
  double neighbors_ms() const { return neighbors_ms_; }

 private:
  std::vector<float> splat_blur(const std::vector<float>& values, uint32_t channels,
                                LatticeMeanFieldTimes* times) const;
  int32_t find(const int16_t* key) const;
  int32_t insert(const int16_t* key);

  uint32_t dims_ = 0;
  size_t n_ = 0;
  std::vector<uint32_t> groups_;
  // Lattice points: d coordinates and the group (kept as an int16 too).
  std::vector<int16_t> keys_;            // lattice_points x (d + 1)
  std::vector<int32_t> table_;           // open addressing over keys_, -1 empty
  std::vector<int16_t> point_keys_;      // N x (d + 1) x (d + 1): each simplex vertex's key
  std::vector<int32_t> offsets_;         // N x (d + 1): lattice point of each simplex vertex
  std::vector<float> barycentric_;       // N x (d + 1)
  std::vector<float> self_;              // N
  std::vector<int32_t> neighbors_;       // lattice_points x (d + 1) x 2
  double embed_ms_ = 0;
  double neighbors_ms_ = 0;
};

// Messages: per iteration Q <- softmax(-U + M). The brute force uses the
// exact kernels (and the exact semantic table); the lattice version filters
// as the GPU does (semantic table cut off as in CrfModel::semantic_targets).
std::vector<float> brute_force_mean_field(const engine::CrfModel& model);
// `times`, when given, receives where the time went.
std::vector<float> lattice_mean_field(const engine::CrfModel& model, size_t* lattice_points = nullptr,
                                      LatticeMeanFieldTimes* times = nullptr);

}  // namespace semfuse::reference
