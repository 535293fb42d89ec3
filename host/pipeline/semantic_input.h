#pragma once
// The semantic fusion's input for one frame, made from a segmenter's output:
// the confidences mapped to the depth pixels (confidences_at_depth), the
// reliability weights W^D and W^B of seed 002 (compute_reliability), packed
// into the records the GPU pass reads (engine::quantize_semantic_pixels).
// The reconstruction runs this on the segmenter's worker thread, one frame
// ahead, so the fusion thread only copies the records.

#include <cstdint>
#include <vector>

#include "host/pipeline/reconstruction.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/segmenter.h"

namespace semfuse::host {

std::vector<uint32_t> pack_semantic_input(const Frame& frame, ClassConfidences&& confidences,
                                          const SemanticOptions& semantics, uint32_t classes);

}  // namespace semfuse::host
