#pragma once
// The soft output both simulated segmenters give a pixel
// (simulated_segmenter.h, simulated_network.h): the predicted class's
// confidence, the peak, shrinks with the pixel's quality (low where errors
// are likely, near and far) and where the prediction is wrong; of the rest,
// a tenth is spread over every class and the others go to the predicted
// class's look-alikes (half to the true class when the prediction is
// wrong). The rest never exceeds 1 - peak_min < 0.5 < peak, so the argmax
// is the prediction.

#include <cstddef>
#include <cstdint>

namespace semfuse::host {

struct SoftOutputShape {
  double peak_min = 0.55, peak_max = 0.95;  // peak_min above 0.5
};

// Adds the pixel's confidences to `dst` (`classes` values, zero before):
// `truth` and `predicted` are class indices, `quality` and `jitter` in
// [0, 1], `mistake_row` the predicted class's look-alike shares (`classes`
// values, 0 at `predicted`). One class takes all of it.
inline void add_soft_output(float* dst, uint32_t classes, size_t truth, size_t predicted, double quality,
                            double jitter, const SoftOutputShape& shape, const float* mistake_row) {
  if (classes == 1) {
    dst[0] = 1.0f;
    return;
  }
  double peak = shape.peak_min + (shape.peak_max - shape.peak_min) * quality * (0.4 + 0.6 * jitter);
  if (predicted != truth) peak = shape.peak_min + 0.4 * (peak - shape.peak_min);
  const double rest = 1.0 - peak;
  const double even = 0.1 * rest / (classes - 1);
  double alike = 0.9 * rest;
  if (predicted != truth) {
    dst[truth] += static_cast<float>(0.5 * alike);
    alike *= 0.5;
  }
  const float e = static_cast<float>(even), a = static_cast<float>(alike);
  for (size_t c = 0; c < classes; ++c) dst[c] += e + a * mistake_row[c];
  dst[predicted] = static_cast<float>(peak);
}

}  // namespace semfuse::host
