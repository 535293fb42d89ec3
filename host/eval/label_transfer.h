#pragma once
// Moving labels from a prediction onto the ground-truth mesh, the step that
// lets a reconstruction with its own vertices be scored on ScanNet's
// *_vh_clean_2.ply vertices: each target vertex takes the label of the
// nearest predicted vertex within a distance bound, and label 0 ("no
// prediction") when none is that close, so unreconstructed surface counts
// against the prediction rather than vanishing from the score.
//
// A prediction made on the ground-truth mesh itself (the same vertices, bit
// for bit, in the same order) is taken vertex for vertex, as the benchmark
// scores a submission on *_vh_clean_2.ply: meshes have coincident vertices
// (a wall's and the floor's at their seam), which no nearest-point rule can
// tell apart.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "host/eval/labelled_points.h"

namespace semfuse::host {

struct LabelTransfer {
  std::vector<uint16_t> labels;  // per target vertex; 0 where nothing lies within the bound
  double max_distance = 0.0;     // the bound, metres (inclusive)
  size_t matched = 0;            // targets that found a prediction within the bound
  double mean_distance = 0.0;    // over matched targets, metres (0 when none)
  bool same_vertices = false;    // the prediction was on the target vertices: copied, no search
};

// `targets` holds 3 floats per vertex. Ties in distance go to the
// lowest-numbered source vertex, so the result is deterministic. Throws
// std::invalid_argument for a bound that is not positive and finite.
LabelTransfer transfer_nearest_labels(std::span<const float> targets, const LabelledPoints& source,
                                      double max_distance);

}  // namespace semfuse::host
