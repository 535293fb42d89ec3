#pragma once
// What mean field needs, computed once on the host from a semantic
// TriangleMesh and CrfParams (see crf_params.h). The same model feeds the
// GPU mean field and its CPU twins, so they differ only in how they filter.

#include <cstdint>
#include <vector>

#include "engine/crf/crf_params.h"
#include "engine/crf/floor_prior.h"
#include "engine/mesh/triangle_mesh.h"

namespace semfuse::engine {

// Semantic table entries below this are dropped from the factored semantic
// kernel (its slice then visits fewer class groups); what they would add to
// a message is below 1e-4 w_s of the spatial filter.
constexpr float kSemanticTableCutoff = 1e-4f;
// A group receives messages from at most this many groups (the largest
// table entries; the own group first).
constexpr uint32_t kMaxSemanticTargets = 4;

struct CrfModel {
  uint32_t vertex_count = 0;
  uint32_t class_count = 0;
  float w_a = 0, w_n = 0, w_s = 0;
  uint32_t iterations = 0;
  std::vector<float> unary;       // N x C: -log C'(v), C' of eq. 6 after the floor prior
  std::vector<float> appearance;  // N x 6: position / theta_p, colour / theta_c
  std::vector<float> smoothness;  // N x 6: position / theta_p, normal / theta_n
  std::vector<float> spatial;     // N x 3: position / theta_p
  // Per vertex its argmax class of C'(v), or class_count for a vertex that
  // saw nothing (it takes no part in the semantic kernel).
  std::vector<uint32_t> group;
  // (C + 1) x (C + 1): T(a, b) for classes, 0 in the last row and column.
  std::vector<float> semantic_table;
  // Per group a: up to kMaxSemanticTargets groups b with T(a, b) above the
  // cutoff, the own group first, then by decreasing T; and their weights.
  std::vector<std::vector<uint32_t>> semantic_targets;
  FloorPriorResult floor;
};

// Throws std::invalid_argument for a mesh without class confidences or with
// arrays of the wrong sizes, or bad parameters.
CrfModel build_crf_model(const TriangleMesh& mesh, const CrfParams& params);

// Softmax of -unary per vertex: the mean field's starting marginals.
std::vector<float> unary_marginals(const CrfModel& model);

}  // namespace semfuse::engine
