#include "tests/reference/crf_reference.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "engine/crf/lattice_constants.h"
#include "engine/util/stopwatch.h"

namespace semfuse::reference {
namespace {

uint64_t hash_key(const int16_t* key, uint32_t len) {
  uint64_t h = 1469598103934665603ull;
  for (uint32_t i = 0; i < len; ++i) {
    h ^= uint16_t(key[i]);
    h *= 1099511628211ull;
  }
  return h ^ (h >> 29);
}

void softmax_rows(const std::vector<float>& unary, const std::vector<float>& messages, uint32_t C,
                  std::vector<float>& q) {
  const size_t n = unary.size() / C;
  std::vector<double> e(C);
  for (size_t v = 0; v < n; ++v) {
    double hi = -1e300;
    for (uint32_t k = 0; k < C; ++k) hi = std::max(hi, double(messages[v * C + k]) - unary[v * C + k]);
    // Exponents below -80 are clamped there: exp(-80) is 1.8e-35 next to the
    // largest term's 1, and glibc's exp takes a slow path where it would
    // underflow (the CPU mean field at 1M vertices took 3.8-3.9 s before
    // the clamp, 3.1-3.2 s after).
    double sum = 0;
    for (uint32_t k = 0; k < C; ++k) {
      sum += e[k] = std::exp(std::max(double(messages[v * C + k]) - unary[v * C + k] - hi, -80.0));
    }
    for (uint32_t k = 0; k < C; ++k) q[v * C + k] = float(e[k] / sum);
  }
}

}  // namespace

std::vector<float> exact_gaussian_filter(const std::vector<float>& features, uint32_t dims,
                                         const std::vector<float>& values, uint32_t channels) {
  const size_t n = features.size() / dims;
  std::vector<float> out(n * channels, 0.0f);
  std::vector<double> acc(channels);
  for (size_t i = 0; i < n; ++i) {
    std::fill(acc.begin(), acc.end(), 0.0);
    for (size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      double d2 = 0;
      for (uint32_t a = 0; a < dims; ++a) {
        const double d = double(features[i * dims + a]) - features[j * dims + a];
        d2 += d * d;
      }
      const double k = std::exp(-0.5 * d2);
      for (uint32_t c = 0; c < channels; ++c) acc[c] += k * values[j * channels + c];
    }
    for (uint32_t c = 0; c < channels; ++c) out[i * channels + c] = float(acc[c]);
  }
  return out;
}

int32_t PermutohedralLatticeCpu::find(const int16_t* key) const {
  const uint32_t len = dims_ + 1;
  const size_t mask = table_.size() - 1;
  for (size_t e = hash_key(key, len) & mask;; e = (e + 1) & mask) {
    const int32_t l = table_[e];
    if (l < 0) return -1;
    if (std::memcmp(&keys_[size_t(l) * len], key, len * sizeof(int16_t)) == 0) return l;
  }
}

int32_t PermutohedralLatticeCpu::insert(const int16_t* key) {
  const uint32_t len = dims_ + 1;
  if ((lattice_points() + 1) * 2 > table_.size()) {
    std::vector<int32_t> grown(table_.size() * 2, -1);
    const size_t mask = grown.size() - 1;
    for (size_t l = 0; l < lattice_points(); ++l) {
      size_t e = hash_key(&keys_[l * len], len) & mask;
      while (grown[e] >= 0) e = (e + 1) & mask;
      grown[e] = int32_t(l);
    }
    table_.swap(grown);
  }
  const size_t mask = table_.size() - 1;
  for (size_t e = hash_key(key, len) & mask;; e = (e + 1) & mask) {
    const int32_t l = table_[e];
    if (l < 0) {
      table_[e] = int32_t(lattice_points());
      keys_.insert(keys_.end(), key, key + len);
      return table_[e];
    }
    if (std::memcmp(&keys_[size_t(l) * len], key, len * sizeof(int16_t)) == 0) return l;
  }
}

PermutohedralLatticeCpu::PermutohedralLatticeCpu(const std::vector<float>& features, uint32_t dims,
                                                 const std::vector<uint32_t>& groups)
    : dims_(dims), n_(features.size() / dims), groups_(groups) {
  if (dims < engine::kMinLatticeDims || dims > engine::kMaxLatticeDims) throw std::invalid_argument("lattice dimension out of range");
  if (!groups_.empty() && groups_.size() != n_) throw std::invalid_argument("one group per point");
  const engine::Stopwatch embed_clock;
  const int d = int(dims);
  const uint32_t len = dims + 1;
  table_.assign(1024, -1);
  point_keys_.resize(n_ * len * len);
  offsets_.resize(n_ * len);
  barycentric_.resize(n_ * len);
  std::vector<float> scale(d), elevated(d + 1), bary(d + 2);
  std::vector<int> rem0(d + 1), rank(d + 1);
  for (int i = 0; i < d; ++i) scale[i] = engine::lattice_scale(dims, i);
  std::vector<int16_t> key(len);
  // The blur's response between simplex vertices k = |r - s| apart is
  // 2^-k + 2^-(d+1-k), 1 + 2^-d at k = 0 (the d + 1 directions sum to zero,
  // so an offset has two paths): one value per k, computed once.
  std::vector<double> response(len);
  for (int k = 0; k <= d; ++k) {
    response[k] = k == 0 ? 1.0 + std::pow(2.0, -d) : std::pow(2.0, -k) + std::pow(2.0, -(d + 1 - k));
  }
  for (size_t p = 0; p < n_; ++p) {
    const float* f = &features[p * dims];
    // Elevate onto the hyperplane sum(x) = 0 of R^(d+1).
    float sm = 0;
    for (int j = d; j > 0; --j) {
      const float cf = f[j - 1] * scale[j - 1];
      elevated[j] = sm - float(j) * cf;
      sm += cf;
    }
    elevated[0] = sm;
    // The nearest remainder-0 point and the simplex around the feature.
    int sum = 0;
    for (int i = 0; i <= d; ++i) {
      const float v = elevated[i] / float(d + 1);
      const int up = int(std::ceil(v)) * (d + 1);
      const int down = int(std::floor(v)) * (d + 1);
      rem0[i] = (float(up) - elevated[i] < elevated[i] - float(down)) ? up : down;
      sum += rem0[i];
    }
    sum /= d + 1;
    std::fill(rank.begin(), rank.end(), 0);
    for (int i = 0; i < d; ++i) {
      const float di = elevated[i] - float(rem0[i]);
      for (int j = i + 1; j <= d; ++j) {
        if (di < elevated[j] - float(rem0[j])) {
          ++rank[i];
        } else {
          ++rank[j];
        }
      }
    }
    for (int i = 0; i <= d; ++i) {
      rank[i] += sum;
      if (rank[i] < 0) {
        rank[i] += d + 1;
        rem0[i] += d + 1;
      } else if (rank[i] > d) {
        rank[i] -= d + 1;
        rem0[i] -= d + 1;
      }
    }
    std::fill(bary.begin(), bary.end(), 0.0f);
    for (int i = 0; i <= d; ++i) {
      const float v = (elevated[i] - float(rem0[i])) / float(d + 1);
      bary[d - rank[i]] += v;
      bary[d - rank[i] + 1] -= v;
    }
    bary[0] += 1.0f + bary[d + 1];
    // The simplex's d + 1 vertices: remainder r adds r to coordinates of
    // rank <= d - r and r - (d + 1) to the others.
    for (int r = 0; r <= d; ++r) {
      for (int i = 0; i < d; ++i) {
        const int c = rank[i] <= d - r ? r : r - (d + 1);
        key[i] = int16_t(rem0[i] + c);
      }
      key[d] = int16_t(groups_.empty() ? 0 : groups_[p]);
      std::memcpy(&point_keys_[(p * len + r) * len], key.data(), len * sizeof(int16_t));
      offsets_[p * len + r] = insert(key.data());
      barycentric_[p * len + r] = bary[r];
    }
    // Splat, blur and slice of the point alone.
    double self = 0;
    for (int r = 0; r <= d; ++r) {
      for (int s = 0; s <= d; ++s) self += double(bary[r]) * bary[s] * response[std::abs(r - s)];
    }
    self_.push_back(float(self * engine::lattice_gain(dims)));
  }
  embed_ms_ = embed_clock.elapsed_ms();
  // Each lattice point's two neighbours along every direction.
  const engine::Stopwatch neighbors_clock;
  const size_t L = lattice_points();
  neighbors_.resize(L * len * 2);
  std::vector<int16_t> n1(len), n2(len);
  for (size_t l = 0; l < L; ++l) {
    const int16_t* k = &keys_[l * len];
    for (int j = 0; j <= d; ++j) {
      for (int i = 0; i < d; ++i) {
        n1[i] = int16_t(k[i] - 1);
        n2[i] = int16_t(k[i] + 1);
      }
      if (j < d) {
        n1[j] = int16_t(k[j] + d);
        n2[j] = int16_t(k[j] - d);
      }
      n1[d] = n2[d] = k[d];
      neighbors_[(l * len + j) * 2] = find(n1.data());
      neighbors_[(l * len + j) * 2 + 1] = find(n2.data());
    }
  }
  neighbors_ms_ = neighbors_clock.elapsed_ms();
}

std::vector<float> PermutohedralLatticeCpu::splat_blur(const std::vector<float>& values, uint32_t channels,
                                                      LatticeMeanFieldTimes* times) const {
  const engine::Stopwatch splat_clock;
  const uint32_t len = dims_ + 1;
  const size_t L = lattice_points();
  std::vector<float> a(L * channels, 0.0f), b(L * channels);
  for (size_t p = 0; p < n_; ++p) {
    for (uint32_t r = 0; r < len; ++r) {
      float* dst = &a[size_t(offsets_[p * len + r]) * channels];
      const float w = barycentric_[p * len + r];
      for (uint32_t c = 0; c < channels; ++c) dst[c] += w * values[p * channels + c];
    }
  }
  const engine::Stopwatch blur_clock;
  if (times) times->splat_ms += splat_clock.ms_until(blur_clock.started());
  for (uint32_t j = 0; j < len; ++j) {
    for (size_t l = 0; l < L; ++l) {
      const int32_t i1 = neighbors_[(l * len + j) * 2], i2 = neighbors_[(l * len + j) * 2 + 1];
      const float* self = &a[l * channels];
      float* dst = &b[l * channels];
      for (uint32_t c = 0; c < channels; ++c) {
        const float v1 = i1 >= 0 ? a[size_t(i1) * channels + c] : 0.0f;
        const float v2 = i2 >= 0 ? a[size_t(i2) * channels + c] : 0.0f;
        dst[c] = self[c] + 0.5f * (v1 + v2);
      }
    }
    a.swap(b);
  }
  if (times) times->blur_ms += blur_clock.elapsed_ms();
  return a;
}

std::vector<float> PermutohedralLatticeCpu::filter(const std::vector<float>& values, uint32_t channels,
                                                  LatticeMeanFieldTimes* times) const {
  const uint32_t len = dims_ + 1;
  const std::vector<float> blurred = splat_blur(values, channels, times);
  const engine::Stopwatch slice_clock;
  const float gain = engine::lattice_gain(dims_);
  std::vector<float> out(n_ * channels, 0.0f);
  for (size_t p = 0; p < n_; ++p) {
    float* dst = &out[p * channels];
    for (uint32_t r = 0; r < len; ++r) {
      const float w = barycentric_[p * len + r] * gain;
      const float* src = &blurred[size_t(offsets_[p * len + r]) * channels];
      for (uint32_t c = 0; c < channels; ++c) dst[c] += w * src[c];
    }
  }
  if (times) times->slice_ms += slice_clock.elapsed_ms();
  return out;
}

std::vector<float> PermutohedralLatticeCpu::filter_across(const std::vector<float>& values, uint32_t channels,
                                                          const std::vector<std::vector<uint32_t>>& targets,
                                                          const std::vector<float>& table,
                                                          uint32_t table_size,
                                                          LatticeMeanFieldTimes* times) const {
  const uint32_t len = dims_ + 1;
  const std::vector<float> blurred = splat_blur(values, channels, times);
  const engine::Stopwatch slice_clock;
  const float gain = engine::lattice_gain(dims_);
  std::vector<float> out(n_ * channels, 0.0f);
  std::vector<int16_t> key(len);
  for (size_t p = 0; p < n_; ++p) {
    const uint32_t a = groups_.empty() ? 0 : groups_[p];
    float* dst = &out[p * channels];
    for (uint32_t b : targets[a]) {
      const float t = table[size_t(a) * table_size + b];
      for (uint32_t r = 0; r < len; ++r) {
        std::memcpy(key.data(), &point_keys_[(p * len + r) * len], len * sizeof(int16_t));
        key[dims_] = int16_t(b);
        const int32_t l = b == a ? offsets_[p * len + r] : find(key.data());
        if (l < 0) continue;
        const float w = barycentric_[p * len + r] * gain * t;
        const float* src = &blurred[size_t(l) * channels];
        for (uint32_t c = 0; c < channels; ++c) dst[c] += w * src[c];
      }
    }
  }
  if (times) times->slice_ms += slice_clock.elapsed_ms();
  return out;
}

std::vector<float> brute_force_mean_field(const engine::CrfModel& m) {
  const size_t n = m.vertex_count;
  const uint32_t C = m.class_count, G = C + 1;
  // The pairwise weight of every pair, once: sum_k w_k k(i, j).
  std::vector<float> w(n * n, 0.0f);
  auto d2 = [](const float* a, const float* b, int dims) {
    double s = 0;
    for (int i = 0; i < dims; ++i) s += double(a[i] - b[i]) * (a[i] - b[i]);
    return s;
  };
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const double ka = std::exp(-0.5 * d2(&m.appearance[6 * i], &m.appearance[6 * j], 6));
      const double kn = std::exp(-0.5 * d2(&m.smoothness[6 * i], &m.smoothness[6 * j], 6));
      const double kp = std::exp(-0.5 * d2(&m.spatial[3 * i], &m.spatial[3 * j], 3));
      const double t = m.semantic_table[size_t(m.group[i]) * G + m.group[j]];
      w[i * n + j] = float(m.w_a * ka + m.w_n * kn + m.w_s * kp * t);
    }
  }
  std::vector<float> q = engine::unary_marginals(m), msg(n * C);
  std::vector<double> acc(C);
  for (uint32_t it = 0; it < m.iterations; ++it) {
    for (size_t i = 0; i < n; ++i) {
      std::fill(acc.begin(), acc.end(), 0.0);
      for (size_t j = 0; j < n; ++j) {
        const float wij = w[i * n + j];
        if (wij == 0.0f) continue;
        for (uint32_t k = 0; k < C; ++k) acc[k] += double(wij) * q[j * C + k];
      }
      for (uint32_t k = 0; k < C; ++k) msg[i * C + k] = float(acc[k]);
    }
    softmax_rows(m.unary, msg, C, q);
  }
  return q;
}

std::vector<float> lattice_mean_field(const engine::CrfModel& m, size_t* lattice_points,
                                      LatticeMeanFieldTimes* times) {
  const size_t n = m.vertex_count;
  const uint32_t C = m.class_count, G = C + 1;
  const PermutohedralLatticeCpu appearance(m.appearance, 6);
  const PermutohedralLatticeCpu smoothness(m.smoothness, 6);
  const PermutohedralLatticeCpu semantic(m.spatial, 3, m.group);
  if (times) {
    *times = {};
    for (const PermutohedralLatticeCpu* lattice : {&appearance, &smoothness, &semantic}) {
      times->embed_ms += lattice->embed_ms();
      times->neighbors_ms += lattice->neighbors_ms();
    }
  }
  if (lattice_points) {
    *lattice_points = appearance.lattice_points() + smoothness.lattice_points() + semantic.lattice_points();
  }
  std::vector<float> q = engine::unary_marginals(m), msg(n * C);
  for (uint32_t it = 0; it < m.iterations; ++it) {
    const std::vector<float> fa = appearance.filter(q, C, times);
    const std::vector<float> fn = smoothness.filter(q, C, times);
    const std::vector<float> fs = semantic.filter_across(q, C, m.semantic_targets, m.semantic_table, G, times);
    const engine::Stopwatch update_clock;
    for (size_t i = 0; i < n; ++i) {
      // The lattice sums include j = i: take its own response out.
      const float sa = appearance.self_response(i), sn = smoothness.self_response(i);
      const float ss = semantic.self_response(i) * m.semantic_table[size_t(m.group[i]) * G + m.group[i]];
      for (uint32_t k = 0; k < C; ++k) {
        const size_t x = i * C + k;
        msg[x] = m.w_a * (fa[x] - sa * q[x]) + m.w_n * (fn[x] - sn * q[x]) + m.w_s * (fs[x] - ss * q[x]);
      }
    }
    softmax_rows(m.unary, msg, C, q);
    if (times) times->update_ms += update_clock.elapsed_ms();
  }
  return q;
}

}  // namespace semfuse::reference
