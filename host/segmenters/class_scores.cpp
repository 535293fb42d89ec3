#include "host/segmenters/class_scores.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace semfuse::host {

float exp_nonpositive(float x) {
  // e^x = 2^n e^r, n = round(x / ln 2), |r| <= ln 2 / 2; ln 2 split in a
  // high and a low part (Cody and Waite) so r stays exact; e^r by its Taylor
  // series to r^6 (error r^7 / 7! < 3e-7). Branch-free, so loops over it vectorise.
  x = std::max(x, -87.0f);
  const float t = x * 1.44269504f;
  const int n = static_cast<int>(t - 0.5f);  // truncation of t - 0.5 <= 0: rounds t
  const float nf = static_cast<float>(n);
  const float r = (x - nf * 0.693145751953125f) - nf * 1.428606765330187e-06f;
  float p = 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  return p * std::bit_cast<float>(static_cast<int32_t>((n + 127) << 23));
}

bool class_scores_to_confidences(const float* scores, size_t pixels, size_t m, bool planar, bool logits,
                                 const std::vector<int32_t>& run_index, size_t k, float* out) {
  std::vector<float> transposed;
  if (!planar) {
    transposed.resize(pixels * m);
    for (size_t p = 0; p < pixels; ++p) {
      for (size_t c = 0; c < m; ++c) transposed[c * pixels + p] = scores[p * m + c];
    }
    scores = transposed.data();
  }
  // Tiles of pixels, so that each class plane's slice and the tile's
  // pixel-major output stay in cache: plane by plane over the whole image
  // would sweep the (tens of megabytes of) output once per class.
  constexpr size_t kTile = 512;
  float top[kTile], weight[kTile], sum[kTile];
  uint32_t best[kTile];
  bool any_empty = false;
  for (size_t start = 0; start < pixels; start += kTile) {
    const size_t n = std::min(kTile, pixels - start);
    // The winner and the largest score per pixel.
    std::fill(top, top + n, -std::numeric_limits<float>::infinity());
    std::fill(best, best + n, 0u);
    for (size_t c = 0; c < m; ++c) {
      const float* plane = scores + c * pixels + start;
      for (size_t p = 0; p < n; ++p) {
        const bool higher = plane[p] > top[p];
        top[p] = higher ? plane[p] : top[p];
        best[p] = higher ? static_cast<uint32_t>(c) : best[p];
      }
    }
    for (size_t p = 0; p < n; ++p) {
      // A NaN never wins a comparison, so a pixel of NaNs keeps -inf.
      if (!std::isfinite(top[p])) throw std::domain_error("non-finite values");
    }
    float* tile_out = out + start * k;
    std::fill(tile_out, tile_out + n * k, 0.0f);
    std::fill(sum, sum + n, 0.0f);
    for (size_t c = 0; c < m; ++c) {
      if (run_index[c] < 0) continue;  // its mass is dropped anyway
      const float* plane = scores + c * pixels + start;
      if (logits) {
        for (size_t p = 0; p < n; ++p) weight[p] = exp_nonpositive(plane[p] - top[p]);
      } else {
        for (size_t p = 0; p < n; ++p) {
          if (!std::isfinite(plane[p])) throw std::domain_error("non-finite values");
          weight[p] = plane[p] > 0.0f ? plane[p] : 0.0f;
        }
      }
      float* column = tile_out + static_cast<size_t>(run_index[c]);
      for (size_t p = 0; p < n; ++p) {
        column[p * k] += weight[p];
        sum[p] += weight[p];
      }
    }
    for (size_t p = 0; p < n; ++p) {
      float* v = tile_out + p * k;
      if (run_index[best[p]] < 0 || !(sum[p] > 0.0f)) {
        std::fill(v, v + k, 0.0f);
        any_empty = true;
        continue;
      }
      const float inv = 1.0f / sum[p];
      for (size_t c = 0; c < k; ++c) v[c] *= inv;
    }
  }
  return any_empty;
}

}  // namespace semfuse::host
