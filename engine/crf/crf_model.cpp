#include "engine/crf/crf_model.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace semfuse::engine {
namespace {

void check_positive(const char* name, float v) {
  if (!(v > 0.0f) || !std::isfinite(v)) throw std::invalid_argument(std::string("CRF ") + name + " must be > 0");
}
void check_weight(const char* name, float v) {
  if (!(v >= 0.0f) || !std::isfinite(v)) throw std::invalid_argument(std::string("CRF ") + name + " must be >= 0");
}

// Smallest C'(v) entry: -log of it bounds the unary, since eq. 6 gives 0
// for a class the fusion never saw once lambda_r W(v) reaches 1.
constexpr float kMinProbability = 1e-6f;

}  // namespace

void CrfParams::validate(uint32_t class_count) const {
  if (iterations < 1 || iterations > 100) throw std::invalid_argument("CRF iterations must be in 1 .. 100");
  check_positive("theta_p", theta_p);
  check_positive("theta_c", theta_c);
  check_positive("theta_n", theta_n);
  check_positive("theta_s", theta_s);
  check_weight("w_a", w_a);
  check_weight("w_n", w_n);
  check_weight("w_s", w_s);
  check_weight("lambda_r", lambda_r);
  if (class_count < 1 || class_count > 64) throw std::invalid_argument("CRF class count must be in 1 .. 64");
  if (!confusion.empty()) {
    if (confusion.size() != size_t(class_count) * class_count) {
      throw std::invalid_argument("CRF confusion matrix is not " + std::to_string(class_count) + " x " +
                                  std::to_string(class_count));
    }
    for (float v : confusion) {
      if (!(v >= 0.0f) || !std::isfinite(v)) throw std::invalid_argument("CRF confusion matrix has a negative or non-finite entry");
    }
  }
  if (floor.floor_class >= int32_t(class_count)) throw std::invalid_argument("CRF floor class beyond the class count");
  if (!(floor.max_distance > 0.0f) || !(floor.inlier_distance > 0.0f)) {
    throw std::invalid_argument("CRF floor distances must be > 0");
  }
}

CrfModel build_crf_model(const TriangleMesh& mesh, const CrfParams& params) {
  const uint32_t C = mesh.class_count;
  const size_t n = mesh.vertex_count();
  if (C == 0) throw std::invalid_argument("the CRF needs a mesh with class confidences");
  params.validate(C);
  if (mesh.class_confidences.size() != n * C || mesh.reliability.size() != n || mesh.normals.size() != 3 * n ||
      mesh.colors.size() != 3 * n) {
    throw std::invalid_argument("the CRF's mesh has arrays of inconsistent sizes");
  }
  if (n >= (1ull << 31)) throw std::invalid_argument("the CRF takes at most 2^31 vertices");

  CrfModel m;
  m.vertex_count = static_cast<uint32_t>(n);
  m.class_count = C;
  m.w_a = params.w_a;
  m.w_n = params.w_n;
  m.w_s = params.w_s;
  m.iterations = params.iterations;

  // C(v) normalised; a vertex that saw nothing is uniform.
  std::vector<float> conf(n * C);
  std::vector<uint8_t> observed(n, 0);
  for (size_t v = 0; v < n; ++v) {
    const float* c = &mesh.class_confidences[v * C];
    double sum = 0;
    for (uint32_t k = 0; k < C; ++k) sum += std::max(0.0f, c[k]);
    observed[v] = sum > 0;
    for (uint32_t k = 0; k < C; ++k) conf[v * C + k] = sum > 0 ? float(std::max(0.0f, c[k]) / sum) : 1.0f / C;
  }
  m.floor = apply_floor_prior(mesh.positions, conf, C, params.floor);

  // Eq. 6, the reliability factor clamped to [0, 1].
  m.unary.resize(n * C);
  m.group.resize(n);
  for (size_t v = 0; v < n; ++v) {
    const float r = std::clamp(params.lambda_r * mesh.reliability[v], 0.0f, 1.0f);
    uint32_t best = 0;
    for (uint32_t k = 0; k < C; ++k) {
      const float p = r * conf[v * C + k] + (1.0f - r) / float(C);
      m.unary[v * C + k] = -std::log(std::max(p, kMinProbability));
      if (conf[v * C + k] > conf[v * C + best]) best = k;
    }
    m.group[v] = observed[v] ? best : C;
  }

  // Features in kernel units.
  m.appearance.resize(n * 6);
  m.smoothness.resize(n * 6);
  m.spatial.resize(n * 3);
  for (size_t v = 0; v < n; ++v) {
    for (int a = 0; a < 3; ++a) {
      const float p = mesh.positions[3 * v + a] / params.theta_p;
      m.spatial[3 * v + a] = p;
      m.appearance[6 * v + a] = p;
      m.smoothness[6 * v + a] = p;
      m.appearance[6 * v + 3 + a] = (float(mesh.colors[3 * v + a]) / 255.0f) / params.theta_c;
      m.smoothness[6 * v + 3 + a] = mesh.normals[3 * v + a] / params.theta_n;
    }
  }

  // The semantic table over confusion rows (the identity by default).
  const uint32_t G = C + 1;
  m.semantic_table.assign(size_t(G) * G, 0.0f);
  auto row = [&](uint32_t a, uint32_t k) {
    if (params.confusion.empty()) return a == k ? 1.0f : 0.0f;
    const float* r = &params.confusion[size_t(a) * C];
    const double sum = std::accumulate(r, r + C, 0.0);
    return sum > 0 ? float(r[k] / sum) : (a == k ? 1.0f : 0.0f);
  };
  for (uint32_t a = 0; a < C; ++a) {
    for (uint32_t b = 0; b < C; ++b) {
      double d2 = 0;
      for (uint32_t k = 0; k < C; ++k) d2 += double(row(a, k) - row(b, k)) * (row(a, k) - row(b, k));
      m.semantic_table[a * G + b] = float(std::exp(-d2 / (2.0 * params.theta_s * params.theta_s)));
    }
  }
  m.semantic_targets.resize(G);
  for (uint32_t a = 0; a < C; ++a) {
    std::vector<uint32_t> others;
    for (uint32_t b = 0; b < C; ++b) {
      if (b != a && m.semantic_table[a * G + b] >= kSemanticTableCutoff) others.push_back(b);
    }
    std::stable_sort(others.begin(), others.end(), [&](uint32_t x, uint32_t y) {
      return m.semantic_table[a * G + x] > m.semantic_table[a * G + y];
    });
    m.semantic_targets[a].push_back(a);
    for (uint32_t b : others) {
      if (m.semantic_targets[a].size() == kMaxSemanticTargets) break;
      m.semantic_targets[a].push_back(b);
    }
  }
  return m;
}

std::vector<float> unary_marginals(const CrfModel& model) {
  const uint32_t C = model.class_count;
  std::vector<float> q(model.unary.size());
  for (size_t v = 0; v < model.vertex_count; ++v) {
    const float* u = &model.unary[v * C];
    const float lo = *std::min_element(u, u + C);
    double sum = 0;
    for (uint32_t k = 0; k < C; ++k) sum += q[v * C + k] = std::exp(lo - u[k]);
    for (uint32_t k = 0; k < C; ++k) q[v * C + k] = float(q[v * C + k] / sum);
  }
  return q;
}

}  // namespace semfuse::engine
