#include "host/segmenters/noise_fields.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace semfuse::host {

uint64_t hash_words(std::initializer_list<uint64_t> words) {
  uint64_t h = 0x6A09E667F3BCC909ull;
  for (uint64_t w : words) {
    uint64_t z = h ^ (w + 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    h = z ^ (z >> 31);
  }
  return h;
}

double hash_uniform(std::initializer_list<uint64_t> words) {
  return static_cast<double>(hash_words(words) >> 11) * 0x1.0p-53;
}

CellField::CellField(uint64_t key, uint32_t width, uint32_t height, double cell_size)
    : key_(key), cell_of_pixel_(static_cast<size_t>(width) * height) {
  const double s = std::max(1.0, cell_size);
  const int gx = std::max(1, static_cast<int>(std::ceil(width / s))), gy = std::max(1, static_cast<int>(std::ceil(height / s)));
  cell_count_ = static_cast<size_t>(gx) * gy;
  // One jittered point per grid square.
  std::vector<float> px(cell_count_), py(cell_count_);
  for (int j = 0; j < gy; ++j) {
    for (int i = 0; i < gx; ++i) {
      const uint64_t cell = static_cast<uint64_t>(j) * gx + i;
      px[cell] = static_cast<float>((i + hash_uniform({key, cell, 0xA})) * s);
      py[cell] = static_cast<float>((j + hash_uniform({key, cell, 0xB})) * s);
    }
  }
  // Square by square: a pixel's nearest point is searched among its own
  // square's and the 8 neighbours'. Points two squares away are nearer only
  // in rare corners; leaving them out bends a cell border slightly, as
  // Worley noise usually does.
  for (int j = 0; j < gy; ++j) {
    for (int i = 0; i < gx; ++i) {
      uint32_t candidates[9];
      int count = 0;
      for (int b = std::max(0, j - 1); b <= std::min(gy - 1, j + 1); ++b) {
        for (int a = std::max(0, i - 1); a <= std::min(gx - 1, i + 1); ++a) candidates[count++] = static_cast<uint32_t>(b * gx + a);
      }
      const uint32_t v0 = static_cast<uint32_t>(j * s), v1 = std::min(height, static_cast<uint32_t>(std::ceil((j + 1) * s)));
      const uint32_t u0 = static_cast<uint32_t>(i * s), u1 = std::min(width, static_cast<uint32_t>(std::ceil((i + 1) * s)));
      for (uint32_t v = v0; v < v1; ++v) {
        // Only pixels whose centre lies in this square (the rounded
        // bounds overlap by a pixel).
        if (std::min(gy - 1, static_cast<int>((v + 0.5) / s)) != j) continue;
        const float y = v + 0.5f;
        for (uint32_t u = u0; u < u1; ++u) {
          if (std::min(gx - 1, static_cast<int>((u + 0.5) / s)) != i) continue;
          const float x = u + 0.5f;
          float best = std::numeric_limits<float>::infinity();
          uint32_t best_cell = candidates[0];
          for (int k = 0; k < count; ++k) {
            const float dx = px[candidates[k]] - x, dy = py[candidates[k]] - y, d = dx * dx + dy * dy;
            if (d < best) {
              best = d;
              best_cell = candidates[k];
            }
          }
          cell_of_pixel_[static_cast<size_t>(v) * width + u] = best_cell;
        }
      }
    }
  }
}

std::vector<double> CellField::values(uint64_t salt) const {
  std::vector<double> out(cell_count_);
  for (size_t c = 0; c < cell_count_; ++c) out[c] = value(static_cast<uint32_t>(c), salt);
  return out;
}

}  // namespace semfuse::host
