// The point-to-mesh distance the end-to-end tests score reconstructions with.

#include <gtest/gtest.h>

#include <random>

#include "host/simulation/mesh_distance.h"

namespace semfuse::simulation {
namespace {

using Eigen::Vector3d;

TEST(MeshDistance, ClosestPointMatchesDenseSampling) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const Vector3d p(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const double exact = (closest_point_on_triangle(p, a, b, c) - p).norm();
    double sampled = 1e9;
    const int n = 200;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const Vector3d q = a + (double(i) / n) * (b - a) + (double(j) / n) * (c - a);
        sampled = std::min(sampled, (q - p).norm());
      }
    }
    // The exact distance is never above any sample, and the finest sample
    // is within the sampling step of it.
    EXPECT_LE(exact, sampled + 1e-12);
    EXPECT_GE(exact, sampled - 0.02);
  }
}

TEST(MeshDistance, GridQueryEqualsBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 2.0), small(-0.05, 0.05);
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  for (int t = 0; t < 300; ++t) {
    const Vector3d base(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k) {
      const Vector3d v = base + Vector3d(small(rng), small(rng), small(rng));
      positions.insert(positions.end(), {float(v.x()), float(v.y()), float(v.z())});
      indices.push_back(static_cast<uint32_t>(indices.size()));
    }
  }
  const TriangleMeshDistance grid(positions, indices, 0.1);
  for (int q = 0; q < 300; ++q) {
    const Vector3d p(u(rng), u(rng), u(rng));
    double brute = 0.3;
    for (size_t t = 0; t < indices.size() / 3; ++t) {
      const auto v = [&](size_t i) { return Vector3d(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]); };
      brute = std::min(brute, (closest_point_on_triangle(p, v(3 * t), v(3 * t + 1), v(3 * t + 2)) - p).norm());
    }
    EXPECT_NEAR(grid.distance(p, 0.3), brute, 1e-9);
  }
}

}  // namespace
}  // namespace semfuse::simulation
