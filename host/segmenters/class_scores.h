#pragma once
// A semantic network's per-pixel class scores (logits or probabilities, as
// the model contract declares) turned into the run's class confidences:
// softmax over the model's classes, a pixel whose most likely class is none
// of the run's carries no information (all zero), otherwise the mass of the
// model classes that map to run classes is summed into them and
// renormalised. Works plane by plane with a vectorisable exponential: a
// full-resolution 640x480 output with 20 classes is 6 M exponentials a
// frame, which std::exp takes tens of milliseconds for.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace semfuse::host {

// e^x for x <= 0 (x below -87 gives e^-87), relative error below 3e-7.
float exp_nonpositive(float x);

// `scores`: `pixels` x `model_classes` values, planar (class-major, NCHW)
// or interleaved (pixel-major, NHWC). `run_index[c]`: the run class of model
// class c, or -1. Writes `out` (pixels x run_classes, pixel-major; every
// value). Returns whether any pixel got no information. Throws
// std::domain_error for a non-finite score.
bool class_scores_to_confidences(const float* scores, size_t pixels, size_t model_classes, bool planar, bool logits,
                                 const std::vector<int32_t>& run_index, size_t run_classes, float* out);

}  // namespace semfuse::host
