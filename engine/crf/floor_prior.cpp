#include "engine/crf/floor_prior.h"

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <stdexcept>

namespace semfuse::engine {
namespace {

// RANSAC scores hypotheses on at most this many samples, spread evenly over
// the confident floor vertices (the final fit uses all of them).
constexpr size_t kMaxScoredSamples = 20000;

Eigen::Vector3d point(const std::vector<float>& positions, size_t v) {
  return {positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]};
}

}  // namespace

FloorPriorResult apply_floor_prior(const std::vector<float>& positions, std::vector<float>& confidences,
                                   uint32_t class_count, const FloorPriorParams& params) {
  FloorPriorResult result;
  if (params.floor_class < 0) return result;
  const uint32_t f = static_cast<uint32_t>(params.floor_class);
  if (f >= class_count) throw std::invalid_argument("floor class index beyond the class count");
  const size_t n = positions.size() / 3;

  std::vector<size_t> samples;
  for (size_t v = 0; v < n; ++v) {
    const float* c = &confidences[v * class_count];
    bool argmax = true;
    for (uint32_t k = 0; k < class_count && argmax; ++k) argmax = c[k] <= c[f];
    if (argmax && c[f] >= params.confident) samples.push_back(v);
  }
  result.samples = static_cast<uint32_t>(samples.size());
  if (samples.size() < std::max<uint32_t>(params.min_samples, 3)) return result;

  const size_t stride = (samples.size() + kMaxScoredSamples - 1) / kMaxScoredSamples;
  std::vector<Eigen::Vector3d> scored;
  for (size_t i = 0; i < samples.size(); i += stride) scored.push_back(point(positions, samples[i]));

  // mt19937_64's sequence is fixed by the standard; the index is taken with
  // a plain modulo so no library-specific distribution enters the result.
  std::mt19937_64 rng(params.seed);
  Eigen::Vector3d best_n(0, 0, 1);
  double best_d = 0;
  size_t best_count = 0;
  for (uint32_t it = 0; it < params.iterations; ++it) {
    const Eigen::Vector3d a = point(positions, samples[rng() % samples.size()]);
    const Eigen::Vector3d b = point(positions, samples[rng() % samples.size()]);
    const Eigen::Vector3d c = point(positions, samples[rng() % samples.size()]);
    Eigen::Vector3d nrm = (b - a).cross(c - a);
    const double len = nrm.norm();
    if (len < 1e-9) continue;  // collinear draw
    nrm /= len;
    const double d = -nrm.dot(a);
    size_t count = 0;
    for (const auto& p : scored) count += std::abs(nrm.dot(p) + d) <= params.inlier_distance;
    if (count > best_count) {
      best_count = count;
      best_n = nrm;
      best_d = d;
    }
  }
  if (best_count < 3) return result;

  // Least-squares refit on every sample within the band of the best hypothesis.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> inliers;
  for (size_t v : samples) {
    const Eigen::Vector3d p = point(positions, v);
    if (std::abs(best_n.dot(p) + best_d) <= params.inlier_distance) {
      inliers.push_back(p);
      mean += p;
    }
  }
  mean /= double(inliers.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : inliers) cov += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d nrm = eig.eigenvectors().col(0);
  if (nrm.dot(best_n) < 0) nrm = -nrm;
  const double d = -nrm.dot(mean);
  result.plane_found = true;
  result.plane = {float(nrm.x()), float(nrm.y()), float(nrm.z()), float(d)};
  result.inliers = static_cast<uint32_t>(inliers.size());

  for (size_t v = 0; v < n; ++v) {
    float* c = &confidences[v * class_count];
    if (c[f] <= 0.0f || std::abs(nrm.dot(point(positions, v)) + d) <= params.max_distance) continue;
    c[f] = 0.0f;
    double sum = 0;
    for (uint32_t k = 0; k < class_count; ++k) sum += c[k];
    for (uint32_t k = 0; k < class_count; ++k) {
      // A vertex that believed only in floor keeps no opinion: uniform over the rest.
      c[k] = sum > 0 ? float(c[k] / sum) : (k == f ? 0.0f : 1.0f / float(class_count - 1));
    }
    ++result.suppressed;
  }
  return result;
}

}  // namespace semfuse::engine
