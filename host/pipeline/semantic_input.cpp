#include "host/pipeline/semantic_input.h"

#include "engine/fusion/semantic_fusion.h"
#include "host/semantics/reliability.h"

namespace semfuse::host {

std::vector<uint32_t> pack_semantic_input(const Frame& frame, ClassConfidences&& confidences,
                                          const SemanticOptions& semantics, uint32_t classes) {
  const ClassConfidences at_depth = confidences_at_depth(std::move(confidences), frame.width, frame.height);
  const ReliabilityWeights weights =
      compute_reliability(frame.depth.data(), frame.width, frame.height, frame.depth_unit, semantics.depth_weight,
                          semantics.boundary, semantics.naive_weights);
  engine::SemanticFrame sf;
  sf.width = frame.width;
  sf.height = frame.height;
  sf.confidences = at_depth.values.data();
  sf.depth_weight = weights.depth_weight.data();
  sf.boundary_weight = weights.boundary_weight.data();
  return engine::quantize_semantic_pixels(sf, classes);
}

}  // namespace semfuse::host
