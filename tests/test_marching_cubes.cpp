// GPU marching cubes: against the CPU reference mesher (same vertices, same
// order, same triangles), and against analytic surfaces: accuracy, closed
// surfaces watertight and consistently wound, no cracks at block seams, and
// output independent of slot assignment order and of output chunking.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "tests/reference/engine_volume.h"
#include "tests/reference/marching_cubes_reference.h"
#include "tests/support/gpu.h"
#include "tests/support/mesh_checks.h"

namespace semfuse::test {
namespace {

using Sdf = std::function<double(double, double, double)>;

// The volume as the block pool keeps it (TSDF in 16-bit fixed point), which
// is what the GPU meshes: the reference meshes the same values.
reference::BlockMap as_stored(reference::BlockMap volume) {
  for (auto& [coord, block] : volume.blocks) {
    for (reference::Voxel& v : block) v.tsdf = engine::voxel_sample_tsdf(engine::pack_voxel_sample(v.tsdf, v.weight));
  }
  return volume;
}

// Blocks whose centre lies within the surface band are allocated and every
// voxel in them observed with tsdf = clamp(sdf / truncation, -1, 1).
reference::BlockMap analytic_volume(float voxel_size, const Sdf& sdf, int lo, int hi,
                                        double truncation_voxels = 4.0) {
  reference::BlockMap volume;
  volume.voxel_size = voxel_size;
  const double trunc = truncation_voxels * voxel_size;
  const double block = engine::kBlockSide * voxel_size;
  for (int bz = lo; bz < hi; ++bz) {
    for (int by = lo; by < hi; ++by) {
      for (int bx = lo; bx < hi; ++bx) {
        const double cx = (bx + 0.5) * block, cy = (by + 0.5) * block, cz = (bz + 0.5) * block;
        if (std::abs(sdf(cx, cy, cz)) > trunc + block) continue;
        reference::Block& b = volume.blocks[{bx, by, bz}];
        for (int z = 0; z < 8; ++z) {
          for (int y = 0; y < 8; ++y) {
            for (int x = 0; x < 8; ++x) {
              const double px = (bx * 8 + x) * double(voxel_size), py = (by * 8 + y) * double(voxel_size),
                           pz = (bz * 8 + z) * double(voxel_size);
              reference::Voxel& v = b[reference::local_index(x, y, z)];
              v.tsdf = static_cast<float>(std::clamp(sdf(px, py, pz) / trunc, -1.0, 1.0));
              v.weight = 1.0f;
              v.color = {uint8_t(int(px * 300) & 0xFF), uint8_t(int(py * 300) & 0xFF), uint8_t(int(pz * 300) & 0xFF)};
            }
          }
        }
      }
    }
  }
  return volume;
}

Sdf sphere(double cx, double cy, double cz, double r) {
  return [=](double x, double y, double z) { return std::sqrt((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz)) - r; };
}

// Inside of an axis-aligned box is free space (positive), as in a room scan.
Sdf box_room(double x0, double y0, double z0, double x1, double y1, double z1) {
  return [=](double x, double y, double z) {
    const double dx = std::min(x - x0, x1 - x), dy = std::min(y - y0, y1 - y), dz = std::min(z - z0, z1 - z);
    if (dx >= 0 && dy >= 0 && dz >= 0) return std::min({dx, dy, dz});
    const double ox = std::max(0.0, -dx), oy = std::max(0.0, -dy), oz = std::max(0.0, -dz);
    return -std::sqrt(ox * ox + oy * oy + oz * oz);
  };
}

class MarchingCubesTest : public GpuTest {
 protected:
  engine::TriangleMesh gpu_mesh(const reference::BlockMap& volume, uint64_t chunk_bytes = 64ull << 20,
                                bool shuffled = false, uint64_t max_samples_bytes = 0,
                                engine::PoolAccess access = engine::PoolAccess::Addresses,
                                uint64_t max_array_bytes = 0) {
    engine::SparseVolumeParams params;
    params.voxel_size = volume.voxel_size;
    params.initial_blocks = 64;
    // Pages of 64 blocks unless another access is asked for: the pool
    // grows across pages.
    if (access == engine::PoolAccess::Addresses) params.blocks_per_page = 64;
    if (access == engine::PoolAccess::TexelsAndAddresses) params.max_bound_page_bytes = 16 * engine::kBlockBytes;
    engine::SparseVolume gpu_volume(ctx(), params);
    auto blocks = reference::to_engine_blocks(volume);
    if (shuffled) std::shuffle(blocks.begin(), blocks.end(), std::mt19937(7));
    gpu_volume.write_blocks(blocks);
    last_access_ = gpu_volume.voxel_access();
    engine::MarchingCubes mc(ctx(), gpu_volume, chunk_bytes, max_samples_bytes, max_array_bytes);
    engine::MeshExtractionStats stats;
    engine::TriangleMesh mesh = mc.extract(&stats);
    last_chunks_ = stats.chunks;
    return mesh;
  }

  void expect_same_mesh(const engine::TriangleMesh& a, const engine::TriangleMesh& b) {
    ASSERT_EQ(a.vertex_count(), b.vertex_count());
    ASSERT_EQ(a.triangle_count(), b.triangle_count());
    EXPECT_EQ(a.indices, b.indices);
    float worst_position = 0, worst_normal = 0;
    for (size_t i = 0; i < a.positions.size(); ++i) {
      worst_position = std::max(worst_position, std::abs(a.positions[i] - b.positions[i]));
      worst_normal = std::max(worst_normal, std::abs(a.normals[i] - b.normals[i]));
    }
    EXPECT_LE(worst_position, 1e-6f);
    EXPECT_LE(worst_normal, 1e-5f);
    EXPECT_EQ(a.colors, b.colors);
  }

  uint32_t last_chunks_ = 0;
  engine::PoolAccess last_access_ = engine::PoolAccess::Bound;
};

TEST_F(MarchingCubesTest, MatchesReferenceOnSphere) {
  const auto volume = analytic_volume(0.02f, sphere(0.05, -0.03, 0.02, 0.23), -3, 3);
  const auto expected = reference::marching_cubes(as_stored(volume));
  ASSERT_GT(expected.triangle_count(), 1000u);
  expect_same_mesh(gpu_mesh(volume), expected);
}

// The voxel pool reached through one page's bindings and through one page
// larger than a binding: the same mesh as through page addresses.
TEST_F(MarchingCubesTest, MatchesReferenceInEveryPoolAccess) {
  const auto volume = analytic_volume(0.02f, sphere(0.05, -0.03, 0.02, 0.23), -3, 3);
  const auto expected = reference::marching_cubes(as_stored(volume));
  for (const auto access : {engine::PoolAccess::Bound, engine::PoolAccess::TexelsAndAddresses,
                            engine::PoolAccess::Addresses}) {
    expect_same_mesh(gpu_mesh(volume, 64ull << 20, false, 0, access), expected);
    EXPECT_EQ(last_access_, access);
    // And with the TSDF samples read from the pool.
    expect_same_mesh(gpu_mesh(volume, 64ull << 20, false, 1, access), expected);
  }
}

// A block list too long for one binding of its row arrays (262,143 blocks
// on lavapipe): the passes reach those arrays and the neighbour lists by
// device address, and mesh alike, in several emit chunks too.
TEST_F(MarchingCubesTest, MatchesReferenceWithArraysByAddress) {
  const auto volume = analytic_volume(0.02f, sphere(0.05, -0.03, 0.02, 0.23), -3, 3);
  const auto expected = reference::marching_cubes(as_stored(volume));
  const uint64_t two_blocks = 2 * 64 * 2 * sizeof(uint32_t);  // every list is longer
  expect_same_mesh(gpu_mesh(volume, 64ull << 20, false, 0, engine::PoolAccess::Bound, two_blocks), expected);
  expect_same_mesh(gpu_mesh(volume, 1ull << 16, true, 1, engine::PoolAccess::Addresses, two_blocks), expected);
  EXPECT_GT(last_chunks_, 1u);
}

// A sphere with random holes (unobserved voxels) and missing blocks:
// incomplete cubes, vertices dropped, one-sided gradients.
reference::BlockMap partly_observed_sphere(uint32_t seed) {
  auto volume = analytic_volume(0.02f, sphere(0.0, 0.0, 0.0, 0.2), -3, 3);
  std::mt19937 rng(seed);
  for (auto& [coord, block] : volume.blocks) {
    for (auto& v : block) {
      if (rng() % 10 == 0) v.weight = 0.0f;
    }
  }
  for (auto it = volume.blocks.begin(); it != volume.blocks.end();) {
    it = (rng() % 7 == 0) ? volume.blocks.erase(it) : std::next(it);
  }
  return volume;
}

TEST_F(MarchingCubesTest, ReadsThePoolWhenTheSamplesWouldNotFitABinding) {
  // A samples bound of one byte stands in for a volume of more than 65,535
  // blocks on lavapipe: the passes read TSDF and weight from the pool (here
  // over several voxel pages).
  const auto volume = partly_observed_sphere(5);
  ASSERT_GT(volume.blocks.size(), 64u);  // more than one voxel page
  const auto expected = reference::marching_cubes(as_stored(volume));
  ASSERT_GT(expected.triangle_count(), 500u);
  expect_same_mesh(gpu_mesh(volume, 64ull << 20, true, 1), expected);
}

TEST_F(MarchingCubesTest, MatchesReferenceOnPartlyObservedVolume) {
  const auto volume = partly_observed_sphere(3);
  const auto expected = reference::marching_cubes(as_stored(volume));
  ASSERT_GT(expected.triangle_count(), 500u);
  expect_same_mesh(gpu_mesh(volume), expected);
}

TEST_F(MarchingCubesTest, SphereIsAccurateAndWatertight) {
  const double r = 0.31;
  const Sdf sdf = sphere(0.013, 0.007, -0.021, r);
  const auto mesh = gpu_mesh(analytic_volume(0.02f, sdf, -4, 4));
  ASSERT_GT(mesh.triangle_count(), 1000u);
  const double mean = mean_vertex_distance(mesh, sdf) / 0.02;
  EXPECT_LE(mean, 0.1) << "mean distance to the sphere in voxels";
  EXPECT_CLOSED_AND_ORIENTED(mesh);
  // Euler characteristic of a sphere: V - E + F = 2.
  const long long v = mesh.vertex_count(), f = mesh.triangle_count(), edges = 3 * f / 2;
  EXPECT_EQ(v - edges + f, 2);
  // Vertex normals point out of the sphere (into free space).
  size_t outward = 0;
  for (size_t i = 0; i < mesh.vertex_count(); ++i) {
    const double px = mesh.positions[3 * i] - 0.013, py = mesh.positions[3 * i + 1] - 0.007,
                 pz = mesh.positions[3 * i + 2] + 0.021;
    if (px * mesh.normals[3 * i] + py * mesh.normals[3 * i + 1] + pz * mesh.normals[3 * i + 2] > 0) ++outward;
  }
  EXPECT_EQ(outward, mesh.vertex_count());
}

TEST_F(MarchingCubesTest, BoxRoomIsAccurateAndWatertight) {
  const Sdf sdf = box_room(-0.41, -0.33, -0.27, 0.52, 0.38, 0.29);
  const auto mesh = gpu_mesh(analytic_volume(0.02f, sdf, -5, 5));
  ASSERT_GT(mesh.triangle_count(), 1000u);
  const double mean = mean_vertex_distance(mesh, sdf) / 0.02;
  EXPECT_LE(mean, 0.1) << "mean distance to the walls in voxels";
  EXPECT_CLOSED_AND_ORIENTED(mesh);
}

TEST_F(MarchingCubesTest, NoCracksAtBlockSeams) {
  // A tilted plane through a 6x6x6-block region: it crosses dozens of block
  // seams. Open edges may only lie on the region's outer boundary.
  const float voxel = 0.02f;
  const Sdf plane = [](double x, double y, double z) { return (0.3 * x + 0.2 * y + z - 0.011) / std::sqrt(1.13); };
  reference::BlockMap volume = analytic_volume(voxel, plane, -3, 3, 4.0);
  const auto mesh = gpu_mesh(volume);
  ASSERT_GT(mesh.triangle_count(), 1000u);
  const double lo = -3 * 8 * voxel, hi = (3 * 8 - 1) * voxel;  // outermost voxel lattice planes
  std::map<std::pair<uint32_t, uint32_t>, int> undirected;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = mesh.indices[3 * t + k], b = mesh.indices[3 * t + (k + 1) % 3];
      undirected[{std::min(a, b), std::max(a, b)}]++;
    }
  }
  auto on_outer_boundary = [&](uint32_t v) {
    for (int k = 0; k < 2; ++k) {  // x and y: the plane leaves the region through them
      const double p = mesh.positions[3 * v + k];
      if (std::abs(p - lo) < 1.01 * voxel || std::abs(p - hi) < 1.01 * voxel) return true;
    }
    return false;
  };
  size_t open_edges = 0, inner_open_edges = 0;
  for (const auto& [edge, n] : undirected) {
    EXPECT_LE(n, 2);
    if (n == 1) {
      ++open_edges;
      if (!on_outer_boundary(edge.first) || !on_outer_boundary(edge.second)) ++inner_open_edges;
    }
  }
  EXPECT_GT(open_edges, 0u) << "the plane's rim should be open";
  EXPECT_EQ(inner_open_edges, 0u) << "open edges inside the region are cracks";
  EXPECT_LE(mean_vertex_distance(mesh, plane) / voxel, 0.01);
}

TEST_F(MarchingCubesTest, OrderIsIndependentOfSlotAssignment) {
  const auto volume = analytic_volume(0.02f, sphere(0.0, 0.01, 0.0, 0.25), -3, 3);
  expect_same_mesh(gpu_mesh(volume, 64ull << 20, false), gpu_mesh(volume, 64ull << 20, true));
}

TEST_F(MarchingCubesTest, ChunkedOutputEqualsSingleChunk) {
  const auto volume = analytic_volume(0.02f, sphere(0.0, 0.0, 0.02, 0.27), -3, 3);
  const auto whole = gpu_mesh(volume);
  EXPECT_EQ(last_chunks_, 1u);
  const auto chunked = gpu_mesh(volume, 8192);
  EXPECT_GT(last_chunks_, 5u);
  expect_same_mesh(chunked, whole);
}

TEST_F(MarchingCubesTest, MatchesReferenceOnFarApartBlocks) {
  // Two spheres a thousand blocks apart: the host links blocks through a
  // hash map, not a grid over their bounding box.
  auto volume = analytic_volume(0.02f, sphere(0.0, 0.0, 0.0, 0.1), -2, 2);
  const auto far = analytic_volume(0.02f, sphere(160.05, 160.03, 160.07, 0.1), 998, 1003);
  ASSERT_FALSE(far.blocks.empty());
  for (const auto& [coord, block] : far.blocks) volume.blocks[coord] = block;
  const auto expected = reference::marching_cubes(as_stored(volume));
  ASSERT_GT(expected.triangle_count(), 500u);
  expect_same_mesh(gpu_mesh(volume), expected);
}

TEST_F(MarchingCubesTest, ReusedMesherFollowsAGrowingVolume) {
  // The mesher keeps its buffers between extractions: they must grow with
  // the volume, and pipelines follow the pool's new pages.
  engine::SparseVolumeParams params;
  params.voxel_size = 0.02f;
  params.initial_blocks = 64;
  params.blocks_per_page = 64;
  engine::SparseVolume gpu_volume(ctx(), params);
  auto volume = analytic_volume(0.02f, sphere(0.0, 0.0, 0.0, 0.09), -2, 2);
  gpu_volume.write_blocks(reference::to_engine_blocks(volume));
  engine::MarchingCubes mc(ctx(), gpu_volume);
  const uint32_t pages_before = gpu_volume.page_count();
  expect_same_mesh(mc.extract(), reference::marching_cubes(as_stored(volume)));

  const auto larger = analytic_volume(0.02f, sphere(0.01, -0.02, 0.03, 0.29), -3, 3);
  for (const auto& [coord, block] : larger.blocks) volume.blocks[coord] = block;
  gpu_volume.write_blocks(reference::to_engine_blocks(larger));
  EXPECT_GT(gpu_volume.page_count(), pages_before);
  const auto expected = reference::marching_cubes(as_stored(volume));
  const auto grown = mc.extract();
  expect_same_mesh(grown, expected);
  expect_same_mesh(mc.extract(), grown);
}

TEST_F(MarchingCubesTest, EmptyVolumeGivesEmptyMesh) {
  reference::BlockMap volume;
  const auto mesh = gpu_mesh(volume);
  EXPECT_EQ(mesh.vertex_count(), 0u);
  EXPECT_EQ(mesh.triangle_count(), 0u);
}

}  // namespace
}  // namespace semfuse::test
