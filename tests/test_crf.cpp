// The fully connected CRF (engine/crf) against its CPU twins
// (tests/reference/crf_reference.h): the GPU permutohedral lattice against
// the exact Gaussian filter on random 3-D and 6-D points and against the
// CPU lattice; GPU mean field against the brute-force O(N^2) mean field on
// a 3,600-vertex labelled patch; the floor prior on a floor with a table top
// above it; determinism; bad input.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include "engine/crf/crf_model.h"
#include "engine/crf/dense_crf.h"
#include "engine/crf/floor_prior.h"
#include "engine/crf/gpu_lattice.h"
#include "engine/fusion/tsdf_integrator.h"
#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "host/crf/crf_setup.h"
#include "host/scan/scan_source.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/handheld_trajectory.h"
#include "tests/reference/crf_reference.h"
#include "host/simulation/rgbd_renderer.h"
#include "tests/support/gpu.h"
#include "tests/support/rendered_frames.h"

namespace semfuse::test {
namespace {

using engine::CrfParams;
using engine::TriangleMesh;

// Points along a wavy 2-D sheet in kernel units (a mesh surface is what the
// CRF filters), the extra coordinates smooth functions plus noise, so every
// point has neighbours in all d dimensions.
std::vector<float> sheet_points(uint32_t dims, size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> f(n * dims);
  for (size_t i = 0; i < n; ++i) {
    const float x = 12.0f * u(rng), y = 12.0f * u(rng);
    float* p = &f[i * dims];
    p[0] = x;
    p[1] = y;
    p[2] = 0.8f * std::sin(0.5f * x) + 0.3f * u(rng);
    for (uint32_t k = 3; k < dims; ++k) p[k] = 1.5f * std::sin(0.2f * k * x + 0.3f * y) + 0.4f * u(rng);
  }
  return f;
}

// Random points filling a 3-D box.
std::vector<float> volume_points(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 7.0f);
  std::vector<float> f(n * 3);
  for (float& x : f) x = u(rng);
  return f;
}

struct FilterError {
  double mean_relative = 0, max_relative = 0;
};

// Relative error of `got` against `want` over points whose exact weight sum
// (channel 0 holds ones) is at least `min_mass` (away from the cloud's rim).
FilterError compare(const std::vector<float>& got, const std::vector<float>& want, uint32_t channels, double min_mass) {
  FilterError e;
  size_t count = 0;
  for (size_t i = 0; i < want.size() / channels; ++i) {
    if (want[i * channels] < min_mass) continue;
    for (uint32_t c = 0; c < channels; ++c) {
      const double r = std::abs(double(got[i * channels + c]) - want[i * channels + c]) / want[i * channels];
      e.mean_relative += r;
      e.max_relative = std::max(e.max_relative, r);
      ++count;
    }
  }
  if (count) e.mean_relative /= double(count);
  return e;
}

// How many entries of two equally long results differ at all (0: the same
// to the bit).
size_t differing(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  size_t n = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) n += a[i] != b[i];
  return n;
}

std::vector<float> random_values(size_t n, uint32_t channels, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> v(n * channels);
  for (size_t i = 0; i < n; ++i) {
    v[i * channels] = 1.0f;
    for (uint32_t c = 1; c < channels; ++c) v[i * channels + c] = u(rng);
  }
  return v;
}

class Crf : public GpuTest {};

// Returns the GPU lattice's build statistics.
engine::LatticeBuildStats check_lattice(engine::vk::Context& ctx, const std::vector<float>& f, uint32_t dims,
                                        double mean_tol, double max_tol) {
  const size_t n = f.size() / dims;
  const uint32_t channels = 6;  // two vec4 groups, the second partly padding
  const std::vector<float> v = random_values(n, channels, 7);
  const std::vector<float> exact = reference::exact_gaussian_filter(f, dims, v, channels);
  engine::CrfPipelines pipelines(ctx);
  engine::GpuLattice gpu(ctx, pipelines, f, dims);
  const std::vector<float> got = gpu.filter(v, channels);
  // The CPU twin: the same lattice, the same sums up to float rounding.
  const reference::PermutohedralLatticeCpu cpu(f, dims);
  std::vector<float> twin = cpu.filter(v, channels);
  for (size_t i = 0; i < n; ++i) {
    for (uint32_t c = 0; c < channels; ++c) twin[i * channels + c] -= cpu.self_response(i) * v[i * channels + c];
  }
  EXPECT_EQ(gpu.lattice_points(), cpu.lattice_points());
  const FilterError vs_twin = compare(got, twin, channels, 1.0);
  EXPECT_LT(vs_twin.max_relative, 1e-3) << dims << "-D lattice: GPU vs CPU lattice";
  const double mass = dims == 3 ? 20.0 : 8.0;
  const FilterError vs_exact = compare(got, exact, channels, mass);
  EXPECT_LT(vs_exact.mean_relative, mean_tol) << dims << "-D lattice vs exact Gaussian";
  EXPECT_LT(vs_exact.max_relative, max_tol) << dims << "-D lattice vs exact Gaussian";
  std::printf("%u-D, %zu points, %u lattice points (%u rebuilds): vs exact mean %.4f max %.4f; vs CPU lattice max %.2e\n",
              dims, n, gpu.lattice_points(), gpu.build_stats().rebuilds, vs_exact.mean_relative, vs_exact.max_relative,
              vs_twin.max_relative);
  return gpu.build_stats();
}

TEST_F(Crf, LatticeMatchesExactGaussian3D) {
  // The lattice is an approximation (Adams et al. report errors of this
  // order): about 8% mean error per channel, under 35% at worst.
  check_lattice(ctx(), volume_points(4000, 1), 3, 0.12, 0.35);
  check_lattice(ctx(), sheet_points(3, 4000, 2), 3, 0.12, 0.35);
}

TEST_F(Crf, LatticeMatchesExactGaussian6D) { check_lattice(ctx(), sheet_points(6, 4000, 3), 6, 0.12, 0.6); }

// Splat lists longer than one binding (N (d + 1) entries of 8 bytes: 2.4
// million vertices of a 6-D lattice fill lavapipe's 128 MiB) are written
// window by window. With 4 KiB windows the lists take dozens of them, and
// the filter gives the same sums to the bit.
TEST_F(Crf, SplatListsWrittenInWindowsFilterTheSame) {
  const std::vector<float> f = sheet_points(6, 3000, 8);
  const std::vector<float> v = random_values(3000, 8, 9);
  engine::CrfPipelines pipelines(ctx());
  engine::GpuLattice whole(ctx(), pipelines, f, 6);
  engine::GpuLattice windowed(ctx(), pipelines, f, 6, {}, 1, nullptr, 4096);
  EXPECT_EQ(whole.build_stats().list_windows, 1u);
  EXPECT_GE(windowed.build_stats().list_windows, 3000u * 7 * 8 / 4096);
  EXPECT_EQ(windowed.lattice_points(), whole.lattice_points());
  EXPECT_EQ(differing(whole.filter(v, 8), windowed.filter(v, 8)), 0u);
}

// The hash starts with room for 3N lattice points; a sheet with many lone
// points far from it (each its own d + 1 lattice points) needs more, and
// the build starts over with a larger table: same lattice as the CPU twin's,
// same sums.
TEST_F(Crf, LatticeOutgrowingItsHashIsRebuilt) {
  std::vector<float> f = sheet_points(6, 1000, 4);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> far(20.0f, 60.0f);
  for (int i = 0; i < 2000 * 6; ++i) f.push_back(far(rng));
  // check_lattice compares with the CPU twin (same lattice points, sums
  // within 1e-3); the exact Gaussian's bounds are left loose here, since
  // lone points have nothing to filter.
  const engine::LatticeBuildStats stats = check_lattice(ctx(), f, 6, 1.0, 10.0);
  EXPECT_GE(stats.rebuilds, 1u);
  EXPECT_GT(stats.lattice_points, 2u * 3000u);
}

// A vertex's fused confidences over mesh.class_count classes, with noise,
// leaning towards a wrong class one time in five, and its reliability
// between 0.2 and 0.6.
void add_fused_labels(TriangleMesh& mesh, uint32_t truth, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const uint32_t classes = mesh.class_count;
  std::vector<float> conf(classes);
  for (float& c : conf) c = 0.1f * u(rng);
  const uint32_t lean = u(rng) < 0.2f ? uint32_t(u(rng) * (classes - 0.01f)) : truth;
  conf[lean] += 0.6f;
  conf[truth] += 0.3f;
  float sum = 0;
  for (float c : conf) sum += c;
  for (float c : conf) mesh.class_confidences.push_back(c / sum);
  mesh.reliability.push_back(0.2f + 0.4f * u(rng));
}

// A 60 x 60 patch at 2 cm (3,600 vertices) folded along x = 0.6 m: three
// regions (classes 0, 1, 2 of 5) with their own colours, noisy fused
// confidences (a fifth of the vertices lean towards a wrong class) and
// reliabilities between 0.2 and 0.6.
TriangleMesh labelled_patch(uint32_t seed, uint32_t classes = 5) {
  if (classes < 3) throw std::invalid_argument("labelled_patch: three regions need three classes");
  TriangleMesh mesh;
  mesh.class_count = classes;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int j = 0; j < 60; ++j) {
    for (int i = 0; i < 60; ++i) {
      const float x = 0.02f * i, y = 0.02f * j;
      const bool folded = x > 0.6f;
      mesh.positions.insert(mesh.positions.end(), {x, y, folded ? 0.5f * (x - 0.6f) : 0.0f});
      const float nz = folded ? 0.894f : 1.0f, nx = folded ? -0.447f : 0.0f;
      mesh.normals.insert(mesh.normals.end(), {nx, 0.0f, nz});
      const uint32_t truth = folded ? 2 : (y > 0.6f ? 1 : 0);
      const uint8_t base[3][3] = {{200, 60, 60}, {60, 200, 60}, {60, 60, 200}};
      for (int c = 0; c < 3; ++c) mesh.colors.push_back(uint8_t(base[truth][c] + 20 * (u(rng) - 0.5f)));
      add_fused_labels(mesh, truth, rng);
    }
  }
  return mesh;
}

uint32_t argmax(const float* p, uint32_t n) {
  uint32_t best = 0;
  for (uint32_t k = 1; k < n; ++k) best = p[k] > p[best] ? k : best;
  return best;
}

struct Agreement {
  double max_difference = 0;
  double same_label = 0;
};

Agreement agreement(const std::vector<float>& a, const std::vector<float>& b, uint32_t C) {
  Agreement r;
  size_t same = 0;
  for (size_t v = 0; v < a.size() / C; ++v) {
    for (uint32_t k = 0; k < C; ++k) r.max_difference = std::max(r.max_difference, double(std::abs(a[v * C + k] - b[v * C + k])));
    same += argmax(&a[v * C], C) == argmax(&b[v * C], C);
  }
  r.same_label = double(same) / double(a.size() / C);
  return r;
}

TEST_F(Crf, MeanFieldMatchesBruteForce) {
  const TriangleMesh mesh = labelled_patch(4);
  CrfParams params;
  // A confusion matrix where classes 0 and 1 are often mistaken for each
  // other, so the semantic kernel joins two groups.
  params.confusion.assign(25, 0.02f);
  for (int k = 0; k < 5; ++k) params.confusion[k * 5 + k] = 0.9f;
  params.confusion[0 * 5 + 1] = params.confusion[1 * 5 + 0] = 0.5f;
  const engine::CrfModel model = engine::build_crf_model(mesh, params);
  ASSERT_GE(model.semantic_targets[0].size(), 2u);
  EXPECT_EQ(model.semantic_targets[0][1], 1u);  // the most similar row first

  engine::DenseCrf crf(ctx());
  engine::CrfStats stats;
  const std::vector<float> gpu = crf.infer(model, &stats);
  const std::vector<float> exact = reference::brute_force_mean_field(model);
  const std::vector<float> cpu_lattice = reference::lattice_mean_field(model);
  const Agreement vs_exact = agreement(gpu, exact, model.class_count);
  const Agreement vs_twin = agreement(gpu, cpu_lattice, model.class_count);
  std::printf("GPU vs brute force: max marginal difference %.4f, same label %.4f; vs CPU lattice %.2e, %.4f; "
              "lattice points %u + %u + %u\n",
              vs_exact.max_difference, vs_exact.same_label, vs_twin.max_difference, vs_twin.same_label,
              stats.appearance_lattice_points, stats.smoothness_lattice_points, stats.semantic_lattice_points);
  EXPECT_LT(vs_exact.max_difference, 0.05);
  EXPECT_GE(vs_exact.same_label, 0.99);
  EXPECT_LT(vs_twin.max_difference, 1e-3);
  EXPECT_EQ(stats.iterations, 5u);

  // The CRF repairs the leaning vertices: more labels right than the argmax of C(v).
  size_t right_before = 0, right_after = 0;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const float x = mesh.positions[3 * v], y = mesh.positions[3 * v + 1];
    const uint32_t truth = x > 0.6f ? 2 : (y > 0.6f ? 1 : 0);
    right_before += argmax(&mesh.class_confidences[5 * v], 5) == truth;
    right_after += argmax(&gpu[5 * v], 5) == truth;
  }
  EXPECT_GT(right_after, right_before + mesh.vertex_count() / 10);

  // Same input, same bytes.
  const std::vector<float> again = crf.infer(model);
  EXPECT_EQ(0, std::memcmp(gpu.data(), again.data(), gpu.size() * sizeof(float)));
}

// The paper's kernel weights 100x smaller: with the paper's, the marginals
// of labelled_patch end near 0 and 1; these keep them soft, where the
// lattice's approximation and any error of a pass show.
CrfParams soft_params() {
  CrfParams params;
  params.w_a = 0.1f;
  params.w_n = 0.1f;
  params.w_s = 0.03f;
  return params;
}

// The smallest meshes, where a lattice has a few points and every window
// and list is nearly empty: 1, 2 and 7 vertices 2.8 cm apart, 1, 2 and 5
// classes. The GPU gives the CPU twin's marginals and labels. Against the
// brute-force mean field the lattice is a coarser approximation on so
// sparse a set than on a surface (0.06 at most here, and a near tie can
// flip), so the 0.05 / 99% criterion is the large meshes' test above; a
// lone vertex, whose exact marginals are softmax(-U), stays within 0.01.
TEST_F(Crf, TinyMeshesMatchBruteForce) {
  engine::DenseCrf crf(ctx());
  for (uint32_t classes : {1u, 2u, 5u}) {
    for (size_t vertices : {1u, 2u, 7u}) {
      TriangleMesh patch = labelled_patch(9, std::max(classes, 3u));
      TriangleMesh mesh;
      mesh.class_count = classes;
      for (size_t v = 0; v < vertices; ++v) {
        const size_t from = 61 * v;  // along the patch's diagonal, 2.8 cm apart
        mesh.positions.insert(mesh.positions.end(), &patch.positions[3 * from], &patch.positions[3 * from + 3]);
        mesh.normals.insert(mesh.normals.end(), &patch.normals[3 * from], &patch.normals[3 * from + 3]);
        mesh.colors.insert(mesh.colors.end(), &patch.colors[3 * from], &patch.colors[3 * from + 3]);
        float sum = 0;
        for (uint32_t k = 0; k < classes; ++k) sum += patch.class_confidences[patch.class_count * from + k];
        for (uint32_t k = 0; k < classes; ++k) {
          mesh.class_confidences.push_back(patch.class_confidences[patch.class_count * from + k] / sum);
        }
        mesh.reliability.push_back(patch.reliability[from]);
      }
      const engine::CrfModel model = engine::build_crf_model(mesh, soft_params());
      const std::vector<float> gpu = crf.infer(model);
      const std::vector<float> exact = reference::brute_force_mean_field(model);
      const std::vector<float> twin = reference::lattice_mean_field(model);
      ASSERT_EQ(gpu.size(), vertices * classes);
      const Agreement vs_twin = agreement(gpu, twin, classes), vs_exact = agreement(gpu, exact, classes);
      const std::string what = std::to_string(vertices) + " vertices, " + std::to_string(classes) + " classes";
      EXPECT_LT(vs_twin.max_difference, 1e-3) << what;
      EXPECT_EQ(vs_twin.same_label, 1.0) << what;
      EXPECT_LT(vs_exact.max_difference, vertices == 1 ? 0.01 : 0.1) << what;
      for (size_t v = 0; v < vertices; ++v) {
        double sum = 0;
        for (uint32_t k = 0; k < classes; ++k) {
          EXPECT_TRUE(std::isfinite(gpu[v * classes + k])) << what;
          sum += gpu[v * classes + k];
        }
        EXPECT_NEAR(sum, 1.0, 1e-4) << what;
      }
    }
  }
}

// More classes than one dispatch covers (24): the filters, the logits and
// the normalisation run in two channel chunks, the softmax state carried
// from the first to the second. Against the CPU twin of the same algorithm.
TEST_F(Crf, ManyClassesRunInChunks) {
  TriangleMesh mesh = labelled_patch(6, 30);
  // The folded part's class becomes class 27, in the second chunk.
  for (size_t v = 0; v < mesh.vertex_count(); ++v) std::swap(mesh.class_confidences[30 * v + 2], mesh.class_confidences[30 * v + 27]);
  const engine::CrfModel model = engine::build_crf_model(mesh, soft_params());
  engine::DenseCrf crf(ctx());
  const std::vector<float> gpu = crf.infer(model);
  const std::vector<float> cpu_lattice = reference::lattice_mean_field(model);
  const Agreement a = agreement(gpu, cpu_lattice, model.class_count);
  std::printf("30 classes: GPU vs CPU lattice max marginal difference %.2e, same label %.4f\n", a.max_difference,
              a.same_label);
  EXPECT_LT(a.max_difference, 1e-3);
  EXPECT_GE(a.same_label, 0.999);
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    double sum = 0;
    for (uint32_t k = 0; k < 30; ++k) sum += gpu[30 * v + k];
    ASSERT_NEAR(sum, 1.0, 1e-4) << "vertex " << v;
  }
}

// A mesh too large for 24 classes of marginals in one binding is filtered
// in passes of 16 or 8 classes: the same marginals to the bit, since each
// channel's filter is the same and the softmax state is carried between
// passes as it is between the chunks of more than 24 classes.
TEST_F(Crf, NarrowPassesGiveTheSameMarginals) {
  const TriangleMesh mesh = labelled_patch(4, 20);
  const engine::CrfModel model = engine::build_crf_model(mesh, soft_params());
  engine::DenseCrf crf(ctx());
  engine::CrfStats wide_stats;
  const std::vector<float> wide = crf.infer(model, &wide_stats);
  EXPECT_EQ(wide_stats.pass_groups, 5u);  // 20 classes, one pass
  for (uint32_t groups : {4u, 2u, 1u}) {
    crf.limit_pass_groups(groups);
    engine::CrfStats stats;
    const std::vector<float> narrow = crf.infer(model, &stats);
    EXPECT_EQ(stats.pass_groups, groups);
    EXPECT_EQ(differing(narrow, wide), 0u) << groups << " groups a pass";
  }
  EXPECT_THROW(crf.limit_pass_groups(0), std::invalid_argument);
  EXPECT_THROW(crf.limit_pass_groups(7), std::invalid_argument);
}

// Progress comes before the first step and after each lattice build and
// each iteration, in order, and leaves the marginals as they were (each
// iteration is its own submission either way). A callback that says stop
// ends the run at that step: no marginals, and refine() leaves the mesh's
// confidences as they were.
TEST_F(Crf, ProgressIsReportedAndStopsTheRun) {
  TriangleMesh mesh = labelled_patch(4);
  const CrfParams params = soft_params();
  const engine::CrfModel model = engine::build_crf_model(mesh, params);
  ASSERT_EQ(model.iterations, 5u);
  engine::DenseCrf crf(ctx());
  const std::vector<float> unreported = crf.infer(model);

  std::vector<std::pair<uint32_t, uint32_t>> calls;
  crf.set_progress([&](uint32_t done, uint32_t total) {
    calls.emplace_back(done, total);
    return true;
  });
  engine::CrfStats stats;
  EXPECT_EQ(differing(crf.infer(model, &stats), unreported), 0u);
  EXPECT_FALSE(stats.interrupted);
  const uint32_t steps = 3 + model.iterations;  // three lattices, five iterations
  ASSERT_EQ(calls.size(), steps + 1);
  for (uint32_t i = 0; i <= steps; ++i) EXPECT_EQ(calls[i], std::make_pair(i, steps)) << "call " << i;

  // Before the builds, between them, after them, between iterations, after the last.
  for (uint32_t stop_at : {0u, 2u, 3u, 4u, steps - 1, steps}) {
    uint32_t last = 0;
    crf.set_progress([&](uint32_t done, uint32_t) {
      last = done;
      return done != stop_at;
    });
    engine::CrfStats stopped;
    EXPECT_TRUE(crf.infer(model, &stopped).empty()) << "stopped at " << stop_at;
    EXPECT_TRUE(stopped.interrupted);
    EXPECT_EQ(last, stop_at) << "the run went on after being told to stop";
  }

  const std::vector<float> before = mesh.class_confidences;
  crf.set_progress([](uint32_t done, uint32_t) { return done < 5; });
  EXPECT_TRUE(crf.refine(mesh, params).interrupted);
  EXPECT_EQ(mesh.class_confidences, before);
  crf.set_progress(nullptr);
  EXPECT_FALSE(crf.refine(mesh, params).interrupted);
  EXPECT_EQ(differing(mesh.class_confidences, unreported), 0u);
}

// How many channel groups a filter pass takes: 6 while the marginals' 48
// bytes a vertex fit one binding, then 4 and 2; past that, one clear error.
TEST(CrfPassGroups, NarrowerForLargerMeshes) {
  const uint64_t binding = 128ull << 20;  // lavapipe's maxStorageBufferRange
  EXPECT_EQ(engine::filter_pass_groups(1000000, binding), 6u);
  EXPECT_EQ(engine::filter_pass_groups(2796202, binding), 6u);
  EXPECT_EQ(engine::filter_pass_groups(2796203, binding), 4u);
  EXPECT_EQ(engine::filter_pass_groups(5000000, binding), 2u);
  try {
    engine::filter_pass_groups(9000000, binding);
    FAIL() << "no error for 9 million vertices";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("9000000"), std::string::npos) << e.what();
  }
}

// Lattice values past one binding (a real mesh's smoothness lattice has 2-3
// points per vertex: 128 MiB of 48-byte values at about a million
// vertices) are written window by window of lattice points and read
// through one texel view. With 4 KiB windows a small lattice takes many,
// and the filter gives the same sums to the bit.
TEST_F(Crf, LatticeValuesWrittenInWindowsFilterTheSame) {
  for (uint32_t dims : {3u, 6u}) {
    const std::vector<float> f = dims == 3 ? volume_points(4000, 10) : sheet_points(dims, 4000, 11);
    const std::vector<float> v = random_values(4000, 20, 12);
    engine::CrfPipelines pipelines(ctx());
    engine::GpuLattice lattice(ctx(), pipelines, f, dims);
    // Windows hold whole runs of 256 lattice points: 4 KiB of 48-byte
    // values (24 classes a pass) makes one such run a window.
    EXPECT_EQ(engine::make_lattice_scratch(ctx(), lattice.lattice_points(), 6, 4096).window_points, 256u);
    ASSERT_GT(lattice.lattice_points(), 2u * 256) << "too few lattice points for three windows";
    EXPECT_EQ(differing(lattice.filter(v, 20), lattice.filter(v, 20, 4096)), 0u) << dims << "-D";
  }
}

TEST_F(Crf, SoftMeanFieldMatchesBruteForce) {
  const TriangleMesh mesh = labelled_patch(9);
  const engine::CrfModel model = engine::build_crf_model(mesh, soft_params());
  engine::DenseCrf crf(ctx());
  const std::vector<float> gpu = crf.infer(model);
  const std::vector<float> exact = reference::brute_force_mean_field(model);
  const Agreement a = agreement(gpu, exact, model.class_count);
  const Agreement unary = agreement(engine::unary_marginals(model), exact, model.class_count);
  std::printf("soft: GPU vs brute force max marginal difference %.4f, same label %.4f (the unary alone: %.4f, %.4f)\n",
              a.max_difference, a.same_label, unary.max_difference, unary.same_label);
  EXPECT_LT(a.max_difference, 0.05);
  EXPECT_GE(a.same_label, 0.99);
  EXPECT_GT(unary.max_difference, 0.2);  // the pairwise terms do move the marginals
}

// A marching-cubes mesh of noisy fused depth, as a reconstruction gives the
// CRF, not a patch laid out on a grid: irregular vertex spacing, the
// fused colours, and normals that vary from vertex to vertex, so that the
// smoothness kernel's lattice holds several points per vertex (a fraction
// of one on the patch). At theta_n 0.1 that kernel then adds next to
// nothing: on this crop the marginals without it differ by 1e-4 at most.
// Classes by the normal's main axis (floor, the walls of x and of y,
// tilted), a fifth of the vertices leaning towards a wrong one; the paper's
// weights, under which marginals end near 0 or 1 (so the criterion is on
// labels and the mean difference: a vertex at a near tie may flip whole),
// and soft ones.
TEST_F(Crf, FusedMeshMatchesBruteForce) {
  const auto scene = simulation::AnalyticScene::box_room();
  const auto camera = simulation::PinholeCamera::with_fov(160, 120, 60.0);
  engine::TsdfParams tsdf;
  tsdf.voxel_size = 0.02f;
  engine::SparseVolumeParams vp;
  vp.voxel_size = tsdf.voxel_size;
  engine::SparseVolume volume(ctx(), vp);
  engine::TsdfIntegrator fusion(ctx(), volume, tsdf);
  for (const auto& pose : simulation::handheld_trajectory(scene, 4, 7)) {
    const simulation::RgbdFrame r =
        simulation::render_rgbd(scene, camera, pose, simulation::DepthNoise::kinect_like(), 5, 1);
    const std::vector<uint32_t> rgba = engine::pack_rgba(r.rgb.data(), r.rgb.size() / 3);
    fusion.integrate(fusion_frame(r, camera, &rgba));
  }
  const TriangleMesh fused = engine::MarchingCubes(ctx(), volume).extract();
  ASSERT_GT(fused.vertex_count(), 20000u);

  // The vertices within 0.3 m (on each axis) of a fused vertex, the first
  // in a fixed random order whose box holds 2,500 to 8,000 of them.
  const auto position = [&](size_t v) {
    return Eigen::Vector3f(fused.positions[3 * v], fused.positions[3 * v + 1], fused.positions[3 * v + 2]);
  };
  const auto near = [&](size_t v, size_t c) { return ((position(v) - position(c)).cwiseAbs().maxCoeff() < 0.3f); };
  std::mt19937 rng(4);
  size_t centre = 0;
  for (int tries = 0; tries < 50; ++tries) {
    centre = std::uniform_int_distribution<size_t>(0, fused.vertex_count() - 1)(rng);
    size_t count = 0;
    for (size_t v = 0; v < fused.vertex_count(); ++v) count += near(v, centre);
    if (count >= 2500 && count <= 8000) break;
  }
  const uint32_t C = 5;
  TriangleMesh mesh;
  mesh.class_count = C;
  for (size_t v = 0; v < fused.vertex_count(); ++v) {
    if (!near(v, centre)) continue;
    const Eigen::Vector3f p = position(v);
    mesh.positions.insert(mesh.positions.end(), {p.x(), p.y(), p.z()});
    for (int a = 0; a < 3; ++a) {
      mesh.normals.push_back(fused.normals[3 * v + a]);
      mesh.colors.push_back(fused.colors[3 * v + a]);
    }
    // The region by the normal's main axis (floor or ceiling, the walls of
    // x and of y), tilted normals a class of their own.
    const Eigen::Vector3f n =
        Eigen::Vector3f(fused.normals[3 * v], fused.normals[3 * v + 1], fused.normals[3 * v + 2]).cwiseAbs();
    const uint32_t truth = n.z() > 0.9f ? 0 : n.x() > 0.9f ? 1 : n.y() > 0.9f ? 2 : 3;
    add_fused_labels(mesh, truth, rng);
  }
  ASSERT_GE(mesh.vertex_count(), 2500u);
  ASSERT_LE(mesh.vertex_count(), 8000u);

  for (const bool soft : {false, true}) {
    const engine::CrfModel model = engine::build_crf_model(mesh, soft ? soft_params() : CrfParams{});
    engine::DenseCrf crf(ctx());
    engine::CrfStats stats;
    const std::vector<float> gpu = crf.infer(model, &stats);
    const std::vector<float> exact = reference::brute_force_mean_field(model);
    const Agreement a = agreement(gpu, exact, C);
    const Agreement unary = agreement(engine::unary_marginals(model), exact, C);
    double mean_l1 = 0;
    for (size_t i = 0; i < gpu.size(); ++i) mean_l1 += std::abs(gpu[i] - exact[i]);
    mean_l1 /= double(mesh.vertex_count());
    std::printf("fused mesh%s, %zu vertices, lattice points %u + %u + %u: GPU vs brute force same label %.4f, "
                "mean L1 %.4f, max difference %.4f (the unary alone: same label %.4f)\n",
                soft ? " (soft weights)" : "", mesh.vertex_count(), stats.appearance_lattice_points,
                stats.smoothness_lattice_points, stats.semantic_lattice_points, a.same_label, mean_l1,
                a.max_difference, unary.same_label);
    EXPECT_GE(a.same_label, 0.99);
    EXPECT_LT(mean_l1, 0.05);
    EXPECT_LT(unary.same_label, 0.95);  // the pairwise terms do change labels
  }
}

// A floor (z = 0, 2 x 2 m) and a table top (z = 0.7 m) whose vertices the
// 2D network also called floor: the plane is the floor, and only the table
// top loses its floor confidence.
TEST(CrfFloorPrior, TableTopAboveTheFloorLosesFloor) {
  std::vector<float> positions, conf;
  const uint32_t C = 3, floor = 1;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  size_t floor_vertices = 0;
  for (int j = 0; j < 100; ++j) {
    for (int i = 0; i < 100; ++i) {
      positions.insert(positions.end(), {0.02f * i, 0.02f * j, 0.005f * (u(rng) - 0.5f)});
      conf.insert(conf.end(), {0.1f, 0.8f, 0.1f});
      ++floor_vertices;
    }
  }
  for (int j = 0; j < 40; ++j) {
    for (int i = 0; i < 40; ++i) {
      positions.insert(positions.end(), {0.5f + 0.02f * i, 0.5f + 0.02f * j, 0.7f});
      conf.insert(conf.end(), {0.3f, 0.6f, 0.1f});
    }
  }
  engine::FloorPriorParams params;
  params.floor_class = floor;
  std::vector<float> changed = conf;
  const engine::FloorPriorResult r = engine::apply_floor_prior(positions, changed, C, params);
  ASSERT_TRUE(r.plane_found);
  EXPECT_NEAR(std::abs(r.plane[2]), 1.0f, 1e-3f);
  EXPECT_NEAR(r.plane[3], 0.0f, 0.005f);
  EXPECT_EQ(r.suppressed, 1600u);
  for (size_t v = 0; v < positions.size() / 3; ++v) {
    if (v < floor_vertices) {
      EXPECT_FLOAT_EQ(changed[v * C + floor], 0.8f);
    } else {
      EXPECT_EQ(changed[v * C + floor], 0.0f);
      EXPECT_NEAR(changed[v * C], 0.75f, 1e-6f);
    }
  }
  // Seeded: the same plane again.
  std::vector<float> again = conf;
  const engine::FloorPriorResult r2 = engine::apply_floor_prior(positions, again, C, params);
  EXPECT_EQ(r.plane, r2.plane);
  EXPECT_EQ(changed, again);
  // Through the model: no floor prior without a floor class.
  params.floor_class = -1;
  again = conf;
  EXPECT_FALSE(engine::apply_floor_prior(positions, again, C, params).plane_found);
  EXPECT_EQ(again, conf);
}

TEST_F(Crf, BadInputIsRefused) {
  TriangleMesh mesh = labelled_patch(1);
  engine::DenseCrf crf(ctx());
  CrfParams params;
  TriangleMesh plain = mesh;
  plain.class_count = 0;
  plain.class_confidences.clear();
  EXPECT_THROW(crf.refine(plain, params), std::invalid_argument);
  TriangleMesh short_reliability = mesh;
  short_reliability.reliability.pop_back();
  EXPECT_THROW(crf.refine(short_reliability, params), std::invalid_argument);
  CrfParams bad = params;
  bad.theta_p = 0;
  EXPECT_THROW(crf.refine(mesh, bad), std::invalid_argument);
  bad = params;
  bad.confusion.assign(7, 1.0f);
  EXPECT_THROW(crf.refine(mesh, bad), std::invalid_argument);
  bad = params;
  bad.iterations = 0;
  EXPECT_THROW(crf.refine(mesh, bad), std::invalid_argument);
  TriangleMesh nan_position = mesh;
  nan_position.positions[5] = std::nanf("");
  EXPECT_THROW(crf.refine(nan_position, params), std::invalid_argument);
  engine::CrfPipelines pipelines(ctx());
  const std::vector<float> f(20, 0.0f);
  EXPECT_THROW(engine::GpuLattice(ctx(), pipelines, f, 2), std::invalid_argument);
  // A scene far too wide for 64-bit keys at these kernel widths.
  std::vector<float> wide = {0, 0, 0, 0, 0, 0, 1e6f, 1e6f, 1e6f, 1e6f, 1e6f, 1e6f};
  EXPECT_THROW(engine::GpuLattice(ctx(), pipelines, wide, 6), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::test

namespace semfuse::test {
namespace {

std::filesystem::path scratch_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("semfuse-crf-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(p) << text;
  return p;
}

// The confusion matrix of `semfuse eval` (eval.json's scannet.confusion),
// mapped onto the run's classes and row-normalised; the text format; errors.
TEST(CrfConfusion, FromEvalJsonAndText) {
  const host::ClassSet classes("three", {{1, "wall", {1, 2, 3}}, {2, "floor", {4, 5, 6}}, {5, "chair", {7, 8, 9}}});
  const auto json = scratch_file("eval.json", R"({"scannet": {"confusion": {
      "rows": [1, 2, 5, 7], "columns": [1, 2, 5, 7, "unknown"],
      "counts": [[6, 2, 0, 0, 2], [0, 0, 0, 0, 9], [1, 0, 3, 4, 0], [5, 5, 5, 5, 5]]}}})");
  const std::vector<float> m = host::load_crf_confusion(json, classes);
  ASSERT_EQ(m.size(), 9u);
  EXPECT_FLOAT_EQ(m[0], 0.75f);   // wall: 6 of the 8 counts on scored classes of the set
  EXPECT_FLOAT_EQ(m[1], 0.25f);
  EXPECT_FLOAT_EQ(m[4], 1.0f);    // floor: nothing but unknown, so an identity row
  EXPECT_FLOAT_EQ(m[3], 0.0f);
  EXPECT_FLOAT_EQ(m[6], 0.25f);   // chair: 1, 0, 3 (the table column is not a class of the set)
  EXPECT_FLOAT_EQ(m[8], 0.75f);
  EXPECT_EQ(host::floor_class_index(classes), 1);

  const auto text = scratch_file("confusion.txt", "# true predicted weight\n1 1 3\n1 5 1\n5 5 1\n");
  const std::vector<float> t = host::load_crf_confusion(text, classes);
  EXPECT_FLOAT_EQ(t[0], 0.75f);
  EXPECT_FLOAT_EQ(t[2], 0.25f);
  EXPECT_FLOAT_EQ(t[4], 1.0f);  // no row for floor: always recognised

  EXPECT_THROW(host::load_crf_confusion("/nonexistent/eval.json", classes), host::ScanError);
  const auto bad = scratch_file("bad.json", R"({"voxel": {}})");
  try {
    host::load_crf_confusion(bad, classes);
    ADD_FAILURE() << "no error";
  } catch (const host::ScanError& e) {
    EXPECT_NE(std::string(e.what()).find("no scannet.confusion"), std::string::npos) << e.what();
  }
  engine::CrfParams p;
  EXPECT_THROW(host::apply_crf_setting(p, "w_a"), std::invalid_argument);
  EXPECT_THROW(host::apply_crf_setting(p, "w_a=ten"), std::invalid_argument);
  host::apply_crf_setting(p, "w_a=4.5");
  EXPECT_FLOAT_EQ(p.w_a, 4.5f);
  const engine::CrfParams q = host::crf_params_from_options(classes, "", "iterations=3,theta_p=0.2", false);
  EXPECT_EQ(q.iterations, 3u);
  EXPECT_FLOAT_EQ(q.theta_p, 0.2f);
  EXPECT_EQ(q.floor.floor_class, 1);
  EXPECT_TRUE(q.confusion.empty());
  for (const auto& f : {json, text, bad}) std::filesystem::remove(f);
}

}  // namespace
}  // namespace semfuse::test
