#include "host/segmenters/confidence_resize.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <vector>

namespace semfuse::host {
namespace {

// For each destination index: the two source indices and the second's weight.
struct Taps {
  std::vector<size_t> first, second;
  std::vector<float> weight;
};

Taps taps(size_t dst, size_t src) {
  Taps t;
  t.first.resize(dst);
  t.second.resize(dst);
  t.weight.resize(dst);
  const double scale = static_cast<double>(src) / static_cast<double>(dst);
  for (size_t i = 0; i < dst; ++i) {
    const double x = std::clamp((static_cast<double>(i) + 0.5) * scale - 0.5, 0.0, static_cast<double>(src - 1));
    const size_t x0 = static_cast<size_t>(x);
    t.first[i] = x0;
    t.second[i] = std::min(x0 + 1, src - 1);
    t.weight[i] = static_cast<float>(x - static_cast<double>(x0));
  }
  return t;
}

}  // namespace

void resize_confidences_bilinear(const float* src, size_t sw, size_t sh, float* dst, size_t dw, size_t dh,
                                 size_t k) {
  const Taps tx = taps(dw, sw), ty = taps(dh, sh);
  std::vector<float> row(sw * k);
  size_t blended_y0 = SIZE_MAX;
  float blended_w = -1.0f;
  for (size_t v = 0; v < dh; ++v) {
    // The vertical blend of two source rows, reused while consecutive
    // output rows share it (upsampling by an integer factor repeats weights
    // only at the borders, but clamped rows repeat exactly).
    const size_t y0 = ty.first[v], y1 = ty.second[v];
    const float wy = ty.weight[v];
    if (y0 != blended_y0 || wy != blended_w) {
      const float* a = src + y0 * sw * k;
      const float* b = src + y1 * sw * k;
      for (size_t i = 0; i < sw * k; ++i) row[i] = a[i] + wy * (b[i] - a[i]);
      blended_y0 = y0;
      blended_w = wy;
    }
    float* out = dst + v * dw * k;
    for (size_t u = 0; u < dw; ++u) {
      const float* a = row.data() + tx.first[u] * k;
      const float* b = row.data() + tx.second[u] * k;
      const float w = tx.weight[u];
      float* o = out + u * k;
      for (size_t c = 0; c < k; ++c) o[c] = a[c] + w * (b[c] - a[c]);
    }
  }
}

}  // namespace semfuse::host
