// The procedural marching-cubes table and the CPU reference mesher that the
// GPU mesher is compared against. CPU only.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "engine/mesh/mc_table.h"
#include "tests/reference/block_map.h"
#include "tests/reference/marching_cubes_reference.h"

namespace {

using semfuse::engine::kMcGpuRowWidth;
using semfuse::engine::kMcMaxTrianglesPerCube;
using semfuse::engine::mc_cases;
using semfuse::engine::mc_edges;
using semfuse::engine::mc_table_for_gpu;
using semfuse::engine::TriangleMesh;
using semfuse::engine::BlockCoord;
using semfuse::reference::Block;
using semfuse::reference::BlockMap;
using semfuse::reference::kSignedBlockSide;
using semfuse::reference::marching_cubes;
using semfuse::reference::Voxel;

using Int3 = std::array<int, 3>;

// --- Cube geometry, straight from the conventions in mc_table.h -------------

Int3 corner_offset(int c) { return {c & 1, (c >> 1) & 1, (c >> 2) & 1}; }
int corner_index(const Int3& o) { return o[0] + 2 * o[1] + 4 * o[2]; }

Int3 edge_origin(int e) {
  const auto& me = mc_edges()[e];
  return {me.dx, me.dy, me.dz};
}
int edge_axis(int e) { return mc_edges()[e].axis; }

int edge_corner(int e, int end) {
  Int3 o = edge_origin(e);
  o[edge_axis(e)] += end;
  return corner_index(o);
}

bool corner_inside(int config, int c) { return (config >> c) & 1; }
bool edge_crosses(int config, int e) {
  return corner_inside(config, edge_corner(e, 0)) != corner_inside(config, edge_corner(e, 1));
}

// Face f: normal axis f/2, at coordinate f%2.
bool edge_on_face(int e, int f) { return edge_axis(e) != f / 2 && edge_origin(e)[f / 2] == f % 2; }

// Twice the edge midpoint.
Int3 midpoint2(int e) {
  Int3 p = edge_origin(e);
  for (int& x : p) x *= 2;
  p[edge_axis(e)] += 1;
  return p;
}

Int3 cross(const Int3& a, const Int3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
int dot(const Int3& a, const Int3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Int3 operator-(const Int3& a, const Int3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

// Directed triangle edges (edge id pairs) of one case.
std::multiset<std::pair<int, int>> directed_edges(int config) {
  std::multiset<std::pair<int, int>> out;
  const auto& mc = mc_cases()[config];
  for (int t = 0; t < mc.triangle_count; ++t)
    for (int i = 0; i < 3; ++i) out.insert({mc.edges[3 * t + i], mc.edges[3 * t + (i + 1) % 3]});
  return out;
}

// The case's boundary on face f: directed triangle edges without a reverse,
// with both ends on the face.
std::set<std::pair<int, int>> face_segments(int config, int f) {
  const auto directed = directed_edges(config);
  std::set<std::pair<int, int>> out;
  for (const auto& [a, b] : directed)
    if (directed.count({b, a}) == 0 && edge_on_face(a, f) && edge_on_face(b, f)) out.insert({a, b});
  return out;
}

// --- Meshes ------------------------------------------------------------------

struct Vec3 {
  double x, y, z;
};
Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

Vec3 position(const TriangleMesh& m, uint32_t i) {
  return {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
}
Vec3 normal(const TriangleMesh& m, uint32_t i) { return {m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]}; }

void expect_well_formed(const TriangleMesh& m) {
  ASSERT_EQ(m.positions.size(), 3 * m.vertex_count());
  ASSERT_EQ(m.normals.size(), 3 * m.vertex_count());
  ASSERT_EQ(m.colors.size(), 3 * m.vertex_count());
  ASSERT_EQ(m.indices.size() % 3, 0u);
  std::vector<bool> used(m.vertex_count(), false);
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const uint32_t a = m.indices[3 * t], b = m.indices[3 * t + 1], c = m.indices[3 * t + 2];
    ASSERT_LT(std::max({a, b, c}), m.vertex_count());
    EXPECT_TRUE(a != b && b != c && a != c) << "triangle " << t << " repeats a vertex";
    used[a] = used[b] = used[c] = true;
  }
  // A vertex exists only where a complete cube crosses, and that cube uses it.
  EXPECT_EQ(std::count(used.begin(), used.end(), false), 0);
  for (size_t v = 0; v < m.vertex_count(); ++v) EXPECT_NEAR(norm(normal(m, v)), 1.0, 1e-5) << "vertex " << v;
}

std::map<std::pair<uint32_t, uint32_t>, int> directed_edge_counts(const TriangleMesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> count;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int i = 0; i < 3; ++i) ++count[{m.indices[3 * t + i], m.indices[3 * t + (i + 1) % 3]}];
  return count;
}

// Closed and consistently oriented: every directed edge once, its reverse once.
// Returns the number of undirected edges.
size_t expect_watertight(const TriangleMesh& m) {
  const auto count = directed_edge_counts(m);
  size_t bad = 0;
  for (const auto& [e, n] : count)
    if (n != 1 || count.count({e.second, e.first}) == 0) ++bad;
  EXPECT_EQ(bad, 0u) << "directed edges seen twice or without their reverse";
  return count.size() / 2;
}

// --- Volumes -----------------------------------------------------------------

Voxel& voxel_at(BlockMap& v, int gx, int gy, int gz) {
  const BlockCoord b{semfuse::reference::floor_div(gx, kSignedBlockSide),
                     semfuse::reference::floor_div(gy, kSignedBlockSide),
                     semfuse::reference::floor_div(gz, kSignedBlockSide)};
  Block& block = v.blocks[b];
  return block[semfuse::reference::local_index(gx - b.x * kSignedBlockSide, gy - b.y * kSignedBlockSide,
                                               gz - b.z * kSignedBlockSide)];
}

// Blocks [lo, hi]^3, every voxel observed with random tsdf and color; the
// outermost voxel layer is positive so the zero crossing is closed.
BlockMap random_closed_volume(uint32_t seed, int lo, int hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> tsdf(-1.0f, 1.0f);
  std::uniform_int_distribution<int> channel(0, 255), pick(0, 15);
  BlockMap v;
  v.voxel_size = 0.05f;
  const int g0 = lo * kSignedBlockSide, g1 = (hi + 1) * kSignedBlockSide - 1;
  for (int z = g0; z <= g1; ++z)
    for (int y = g0; y <= g1; ++y)
      for (int x = g0; x <= g1; ++x) {
        Voxel& vox = voxel_at(v, x, y, z);
        const bool border = x == g0 || y == g0 || z == g0 || x == g1 || y == g1 || z == g1;
        vox.tsdf = border ? 1.0f : tsdf(rng);
        if (!border && pick(rng) == 0) vox.tsdf = 0.0f;  // exactly on the surface: counts as outside
        vox.weight = 1.0f;
        vox.color = {static_cast<uint8_t>(channel(rng)), static_cast<uint8_t>(channel(rng)),
                     static_cast<uint8_t>(channel(rng))};
      }
  return v;
}

struct Sphere {
  Vec3 center;  // voxels
  double radius;
  double truncation;
};

// The sphere's clamped sdf on blocks [lo, hi]^3. With band_only, voxels
// farther than the truncation from the surface are left unobserved and
// blocks without any observed voxel are not allocated.
BlockMap sphere_volume(const Sphere& s, int lo, int hi, float voxel_size, bool band_only) {
  BlockMap v;
  v.voxel_size = voxel_size;
  for (int bz = lo; bz <= hi; ++bz)
    for (int by = lo; by <= hi; ++by)
      for (int bx = lo; bx <= hi; ++bx) {
        Block block{};
        bool any = false;
        for (int z = 0; z < kSignedBlockSide; ++z)
          for (int y = 0; y < kSignedBlockSide; ++y)
            for (int x = 0; x < kSignedBlockSide; ++x) {
              const Vec3 g{double(bx * kSignedBlockSide + x), double(by * kSignedBlockSide + y),
                           double(bz * kSignedBlockSide + z)};
              const double sdf = norm(g - s.center) - s.radius;
              Voxel& vox = block[semfuse::reference::local_index(x, y, z)];
              vox.tsdf = static_cast<float>(std::clamp(sdf / s.truncation, -1.0, 1.0));
              vox.weight = (!band_only || std::abs(sdf) < s.truncation) ? 1.0f : 0.0f;
              vox.color = {static_cast<uint8_t>(4 * x + 100), static_cast<uint8_t>(8 * y), static_cast<uint8_t>(30 * z)};
              any = any || vox.weight > 0.0f;
            }
        if (any) v.blocks[BlockCoord{bx, by, bz}] = block;
      }
  return v;
}

void expect_identical(const TriangleMesh& a, const TriangleMesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.colors, b.colors);
  EXPECT_EQ(a.indices, b.indices);
}

// --- Table -------------------------------------------------------------------

TEST(McTable, EdgesFollowTheConvention) {
  // axis x: (b, c2) = (y, z); axis y: (x, z); axis z: (x, y).
  const int expected[12][4] = {{0, 0, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}, {0, 0, 1, 1},
                               {1, 0, 0, 0}, {1, 1, 0, 0}, {1, 0, 0, 1}, {1, 1, 0, 1},
                               {2, 0, 0, 0}, {2, 1, 0, 0}, {2, 0, 1, 0}, {2, 1, 1, 0}};
  for (int e = 0; e < 12; ++e) {
    const auto& me = mc_edges()[e];
    EXPECT_EQ(me.axis, expected[e][0]) << "edge " << e;
    EXPECT_EQ(me.dx, expected[e][1]) << "edge " << e;
    EXPECT_EQ(me.dy, expected[e][2]) << "edge " << e;
    EXPECT_EQ(me.dz, expected[e][3]) << "edge " << e;
  }
}

TEST(McTable, EmptyAndFullCasesHaveNoTriangles) {
  EXPECT_EQ(mc_cases()[0].triangle_count, 0);
  EXPECT_EQ(mc_cases()[255].triangle_count, 0);
}

TEST(McTable, TrianglesUseExactlyTheCrossingEdges) {
  int max_triangles = 0;
  for (int config = 0; config < 256; ++config) {
    const auto& mc = mc_cases()[config];
    ASSERT_LE(mc.triangle_count, kMcMaxTrianglesPerCube);
    max_triangles = std::max<int>(max_triangles, mc.triangle_count);
    std::set<int> used;
    for (int i = 0; i < 3 * mc.triangle_count; ++i) {
      ASSERT_LT(mc.edges[i], 12) << "case " << config;
      EXPECT_TRUE(edge_crosses(config, mc.edges[i])) << "case " << config << " uses edge " << int(mc.edges[i]);
      used.insert(mc.edges[i]);
    }
    for (int i = 3 * mc.triangle_count; i < 3 * kMcMaxTrianglesPerCube; ++i) EXPECT_EQ(mc.edges[i], 0xFF);
    for (int e = 0; e < 12; ++e)
      if (edge_crosses(config, e)) {
        EXPECT_EQ(used.count(e), 1u) << "case " << config << " misses edge " << e;
      }
  }
  EXPECT_EQ(max_triangles, kMcMaxTrianglesPerCube) << "the bound is not tight";
}

// Each case is a set of oriented disks: interior edges once in each
// direction, boundary edges once and only on the cube's faces, every
// crossing on exactly one boundary edge in and one out.
TEST(McTable, EachCaseIsOrientedAndBoundedByFaceSegments) {
  for (int config = 0; config < 256; ++config) {
    const auto directed = directed_edges(config);
    std::map<int, int> out_degree, in_degree;
    for (const auto& [a, b] : directed) {
      EXPECT_EQ(directed.count({a, b}), 1u) << "case " << config;
      if (directed.count({b, a}) != 0) {
        for (int f = 0; f < 6; ++f)
          EXPECT_FALSE(edge_on_face(a, f) && edge_on_face(b, f))
              << "case " << config << ": diagonal " << a << "-" << b << " lies on face " << f;
        continue;
      }
      int faces = 0;
      for (int f = 0; f < 6; ++f) faces += (edge_on_face(a, f) && edge_on_face(b, f)) ? 1 : 0;
      EXPECT_EQ(faces, 1) << "case " << config << ": boundary edge " << a << "-" << b << " is not on a face";
      ++out_degree[a];
      ++in_degree[b];
    }
    for (int e = 0; e < 12; ++e) {
      const int expected = edge_crosses(config, e) ? 1 : 0;
      EXPECT_EQ(out_degree[e], expected) << "case " << config << " edge " << e;
      EXPECT_EQ(in_degree[e], expected) << "case " << config << " edge " << e;
    }
  }
}

// The segments on a face: one per crossing pair, and on an ambiguous face one
// around each inside corner.
TEST(McTable, FaceSegmentsCutOffInsideCornersOnAmbiguousFaces) {
  for (int config = 0; config < 256; ++config)
    for (int f = 0; f < 6; ++f) {
      std::vector<int> crossing, inside_corners;
      for (int e = 0; e < 12; ++e)
        if (edge_on_face(e, f) && edge_crosses(config, e)) crossing.push_back(e);
      for (int c = 0; c < 8; ++c)
        if (corner_offset(c)[f / 2] == f % 2 && corner_inside(config, c)) inside_corners.push_back(c);
      const auto segments = face_segments(config, f);
      ASSERT_EQ(2 * segments.size(), crossing.size()) << "case " << config << " face " << f;
      if (crossing.size() != 4) continue;
      ASSERT_EQ(inside_corners.size(), 2u);
      for (int c : inside_corners) {
        int around = 0;
        for (const auto& [a, b] : segments) {
          const bool touches_a = edge_corner(a, 0) == c || edge_corner(a, 1) == c;
          const bool touches_b = edge_corner(b, 0) == c || edge_corner(b, 1) == c;
          around += (touches_a && touches_b) ? 1 : 0;
        }
        EXPECT_EQ(around, 1) << "case " << config << " face " << f << ": inside corner " << c << " not cut off";
      }
    }
}

// Two cubes sharing a face see the same segments on it, in opposite
// directions: no cracks and consistent orientation across cubes.
TEST(McTable, CubesSharingAFaceAgreeOnItsSegments) {
  for (int n = 0; n < 3; ++n) {
    // Cube A's face n=1 is cube B's face n=0; corners and edges map by
    // clearing / setting bit n of the offset.
    auto edge_to_b = [n](int e) {
      for (int f = 0; f < 12; ++f) {
        Int3 oe = edge_origin(e), of = edge_origin(f);
        oe[n] = 0;
        if (edge_axis(f) == edge_axis(e) && of == oe) return f;
      }
      return -1;
    };
    int pairs = 0;
    for (int a = 0; a < 256; ++a)
      for (int b = 0; b < 256; ++b) {
        bool same_face = true;
        for (int c = 0; c < 8; ++c)
          if (corner_offset(c)[n] == 1 && corner_inside(a, c) != corner_inside(b, c & ~(1 << n))) same_face = false;
        if (!same_face) continue;
        ++pairs;
        std::set<std::pair<int, int>> from_a;
        for (const auto& [p, q] : face_segments(a, 2 * n + 1)) from_a.insert({edge_to_b(q), edge_to_b(p)});
        EXPECT_EQ(from_a, face_segments(b, 2 * n)) << "cases " << a << " and " << b << " across axis " << n;
      }
    EXPECT_EQ(pairs, 256 * 16);
  }
}

// With p_i the edge midpoints, (p1-p0) x (p2-p0) points from inside to
// outside: here, along the crossing edges' inside-to-outside directions.
TEST(McTable, TrianglesFaceAwayFromTheInside) {
  for (int config = 0; config < 256; ++config) {
    const auto& mc = mc_cases()[config];
    for (int t = 0; t < mc.triangle_count; ++t) {
      Int3 p[3], outward{0, 0, 0};
      for (int i = 0; i < 3; ++i) {
        const int e = mc.edges[3 * t + i];
        p[i] = midpoint2(e);
        outward[edge_axis(e)] += corner_inside(config, edge_corner(e, 0)) ? 1 : -1;
      }
      EXPECT_GT(dot(cross(p[1] - p[0], p[2] - p[0]), outward), 0) << "case " << config << " triangle " << t;
    }
  }
  // The plainest case, exactly: only corner 0 inside, normal along (1,1,1).
  const auto& one = mc_cases()[1];
  ASSERT_EQ(one.triangle_count, 1);
  const Int3 p0 = midpoint2(one.edges[0]), p1 = midpoint2(one.edges[1]), p2 = midpoint2(one.edges[2]);
  EXPECT_EQ(cross(p1 - p0, p2 - p0), (Int3{1, 1, 1}));
}

TEST(McTable, GpuLayoutMatchesTheCases) {
  const std::vector<int32_t> rows = mc_table_for_gpu();
  ASSERT_EQ(rows.size(), 256u * kMcGpuRowWidth);
  EXPECT_EQ(kMcGpuRowWidth, 16);
  for (int config = 0; config < 256; ++config) {
    const int32_t* row = &rows[config * kMcGpuRowWidth];
    const auto& mc = mc_cases()[config];
    EXPECT_EQ(row[0], mc.triangle_count);
    for (int i = 1; i < kMcGpuRowWidth; ++i) {
      const int32_t expected = (i - 1 < 3 * mc.triangle_count) ? mc.edges[i - 1] : -1;
      EXPECT_EQ(row[i], expected) << "case " << config << " entry " << i;
    }
  }
}

// --- Reference mesher ----------------------------------------------------------

TEST(McReference, RandomClosedVolumesAreWatertightAndOriented) {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE(seed);
    const BlockMap v = random_closed_volume(seed, -1, 0);
    const TriangleMesh m = marching_cubes(v);
    expect_well_formed(m);
    ASSERT_GT(m.triangle_count(), 1000u);
    expect_watertight(m);
    // Every crossing edge carries a vertex here, in the order blocks (z, y,
    // x), voxels (z, y, x within the block), axes x, y, z.
    std::vector<float> expected_positions;
    for (int bz = -1; bz <= 0; ++bz)
      for (int by = -1; by <= 0; ++by)
        for (int bx = -1; bx <= 0; ++bx)
          for (int lz = 0; lz < 8; ++lz)
            for (int ly = 0; ly < 8; ++ly)
              for (int lx = 0; lx < 8; ++lx)
                for (int a = 0; a < 3; ++a) {
                  const Int3 g{8 * bx + lx, 8 * by + ly, 8 * bz + lz};
                  Int3 w = g;
                  w[a] += 1;
                  const Voxel* p = v.voxel(g[0], g[1], g[2]);
                  const Voxel* q = v.voxel(w[0], w[1], w[2]);
                  if (q == nullptr || (p->tsdf < 0) == (q->tsdf < 0)) continue;
                  const float t = p->tsdf / (p->tsdf - q->tsdf);
                  for (int i = 0; i < 3; ++i)
                    expected_positions.push_back((static_cast<float>(g[i]) + (i == a ? t : 0.0f)) * v.voxel_size);
                }
    EXPECT_EQ(m.positions, expected_positions);
  }
}

// Holes in the observation leave an open mesh, but never a dangling index, a
// non-manifold edge or an orientation flip.
TEST(McReference, PartlyObservedVolumesStayManifoldAndOriented) {
  for (uint32_t seed = 11; seed <= 14; ++seed) {
    SCOPED_TRACE(seed);
    BlockMap v = random_closed_volume(seed, -1, 0);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> pick(0, 9);
    for (auto& [coord, block] : v.blocks)
      for (Voxel& vox : block)
        if (pick(rng) == 0) vox.weight = 0.0f;
    v.blocks.erase(BlockCoord{0, -1, 0});  // and a missing block
    const TriangleMesh m = marching_cubes(v);
    expect_well_formed(m);
    ASSERT_GT(m.triangle_count(), 100u);
    for (const auto& [e, n] : directed_edge_counts(m)) EXPECT_EQ(n, 1) << e.first << "->" << e.second;
  }
}

// A plane x = 3.5 voxels (tsdf rising with x) in one block: exact positions,
// normals, winding and color rounding (ties to even).
TEST(McReference, PlaneGivesExactAttributes) {
  BlockMap v;
  v.voxel_size = 0.25f;
  Block& block = v.blocks[BlockCoord{0, 0, 0}];
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) {
        Voxel& vox = block[semfuse::reference::local_index(x, y, z)];
        vox.tsdf = (static_cast<float>(x) - 3.5f) / 4.0f;
        vox.weight = 1.0f;
        vox.color = {static_cast<uint8_t>(x == 3 ? 10 : 21), static_cast<uint8_t>(x == 3 ? 10 : 23),
                     static_cast<uint8_t>(x == 3 ? 200 : 0)};
      }
  const TriangleMesh m = marching_cubes(v);
  expect_well_formed(m);
  ASSERT_EQ(m.vertex_count(), 64u);
  ASSERT_EQ(m.triangle_count(), 2u * 7 * 7);
  for (uint32_t i = 0; i < m.vertex_count(); ++i) {
    // Vertex order: voxels x fastest, then y, then z; one x-edge each.
    EXPECT_EQ(m.positions[3 * i], 3.5f * 0.25f);
    EXPECT_EQ(m.positions[3 * i + 1], static_cast<float>(i % 8) * 0.25f);
    EXPECT_EQ(m.positions[3 * i + 2], static_cast<float>(i / 8) * 0.25f);
    EXPECT_EQ(m.normals[3 * i], 1.0f);
    EXPECT_EQ(m.normals[3 * i + 1], 0.0f);
    EXPECT_EQ(m.normals[3 * i + 2], 0.0f);
    EXPECT_EQ(m.colors[3 * i], 16);      // 15.5
    EXPECT_EQ(m.colors[3 * i + 1], 16);  // 16.5
    EXPECT_EQ(m.colors[3 * i + 2], 100);
  }
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const Vec3 p0 = position(m, m.indices[3 * t]), p1 = position(m, m.indices[3 * t + 1]),
               p2 = position(m, m.indices[3 * t + 2]);
    const Vec3 n = cross(p1 - p0, p2 - p0);
    EXPECT_GT(n.x, 0.0) << "triangle " << t;
  }
}

// tsdf alternating in sign along x, plus a small y^2 term on layers z > 0.
// At y = z = 0 inside the block every difference cancels and the normal falls
// back to the edge direction; at the block's x = 0 border the x difference is
// one-sided (and doubled) while the y difference is central.
TEST(McReference, NormalsUseOneSidedDifferencesAndFallBack) {
  auto f = [](int x, int y, int z) {
    const float a = (x % 2 == 0) ? 0.5f : -0.5f;
    return z > 0 ? a + 0.005f * static_cast<float>(y * y) : a;
  };
  BlockMap v;
  v.voxel_size = 1.0f;
  Block& block = v.blocks[BlockCoord{0, 0, 0}];
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) {
        Voxel& vox = block[semfuse::reference::local_index(x, y, z)];
        vox.tsdf = f(x, y, z);
        vox.weight = 1.0f;
      }
  const TriangleMesh m = marching_cubes(v);
  expect_well_formed(m);
  // Only x edges cross: one vertex per voxel with x < 7.
  ASSERT_EQ(m.vertex_count(), 7u * 64);
  auto vertex = [](int x, int y, int z) { return static_cast<uint32_t>((z * 8 + y) * 7 + x); };

  for (int x = 1; x < 6; ++x) {
    const uint32_t i = vertex(x, 0, 0);
    EXPECT_EQ(m.positions[3 * i], static_cast<float>(x) + 0.5f);
    EXPECT_EQ(m.normals[3 * i], (x % 2 == 0) ? -1.0f : 1.0f) << "x " << x;  // sign(fb - fa)
    EXPECT_EQ(m.normals[3 * i + 1], 0.0f);
    EXPECT_EQ(m.normals[3 * i + 2], 0.0f);
  }

  // Owner (0, 1, 2): D(0,1,2) = (2 (f(1,1,2) - f(0,1,2)), f(0,2,2) - f(0,0,2), 0),
  // D(1,1,2) = (f(2,1,2) - f(0,1,2), f(1,2,2) - f(1,0,2), 0).
  const double fa = f(0, 1, 2), fb = f(1, 1, 2);
  const double t = fa / (fa - fb);
  const double nx = (1 - t) * 2 * (fb - fa) + t * (f(2, 1, 2) - f(0, 1, 2));
  const double ny = (1 - t) * (f(0, 2, 2) - f(0, 0, 2)) + t * (f(1, 2, 2) - f(1, 0, 2));
  const double len = std::sqrt(nx * nx + ny * ny);
  const uint32_t i = vertex(0, 1, 2);
  EXPECT_NEAR(m.positions[3 * i], t, 1e-6);
  EXPECT_NEAR(m.normals[3 * i], nx / len, 1e-6);
  EXPECT_NEAR(m.normals[3 * i + 1], ny / len, 1e-6);
  EXPECT_EQ(m.normals[3 * i + 2], 0.0f);
}

TEST(McReference, SphereIsAccurateClosedAndOriented) {
  const Sphere s{{-0.63, 0.31, -1.17}, 10.3, 3.0};
  const float voxel_size = 0.04f;
  const BlockMap v = sphere_volume(s, -2, 1, voxel_size, false);
  const TriangleMesh m = marching_cubes(v);
  expect_well_formed(m);
  ASSERT_GT(m.triangle_count(), 2000u);

  double sum_error = 0.0, max_error = 0.0, max_normal_angle = 0.0;
  for (uint32_t i = 0; i < m.vertex_count(); ++i) {
    const Vec3 p = position(m, i);
    const Vec3 g{p.x / voxel_size, p.y / voxel_size, p.z / voxel_size};
    const Vec3 r = g - s.center;
    const double error = std::abs(norm(r) - s.radius);
    sum_error += error;
    max_error = std::max(max_error, error);
    const double c = std::clamp(dot(normal(m, i), r) / norm(r), -1.0, 1.0);
    max_normal_angle = std::max(max_normal_angle, std::acos(c) * 180.0 / std::numbers::pi);
  }
  const double mean_error = sum_error / m.vertex_count();
  EXPECT_LT(mean_error, 0.1) << "voxels";
  EXPECT_LT(max_error, 0.1) << "voxels";
  EXPECT_LT(max_normal_angle, 3.0) << "degrees";

  const size_t edges = expect_watertight(m);
  const long euler = long(m.vertex_count()) - long(edges) + long(m.triangle_count());
  EXPECT_EQ(euler, 2);

  // Winding agrees with the vertex normals, triangle by triangle.
  size_t disagreeing = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const uint32_t a = m.indices[3 * t], b = m.indices[3 * t + 1], c = m.indices[3 * t + 2];
    const Vec3 n = cross(position(m, b) - position(m, a), position(m, c) - position(m, a));
    if (dot(n, normal(m, a) + normal(m, b) + normal(m, c)) <= 0.0) ++disagreeing;
  }
  EXPECT_EQ(disagreeing, 0u);
  RecordProperty("vertices", int(m.vertex_count()));
  RecordProperty("mean_error_voxels", std::to_string(mean_error));
  RecordProperty("max_normal_angle_deg", std::to_string(max_normal_angle));
}

// Leaving voxels beyond the truncation band unobserved (and their blocks
// unallocated) must not change anything near the surface.
TEST(McReference, UnobservedVoxelsAwayFromTheSurfaceChangeNothing) {
  const Sphere s{{0.21, -0.44, 0.37}, 9.6, 3.0};
  const BlockMap full = sphere_volume(s, -2, 1, 0.03f, false);
  const BlockMap band = sphere_volume(s, -2, 1, 0.03f, true);
  ASSERT_LE(band.blocks.size(), full.blocks.size());
  const TriangleMesh a = marching_cubes(full), b = marching_cubes(band);
  ASSERT_GT(a.triangle_count(), 1000u);
  expect_identical(a, b);
}

TEST(McReference, SameInputSameMesh) {
  const BlockMap v = random_closed_volume(99, -1, 0);
  expect_identical(marching_cubes(v), marching_cubes(v));
  const BlockMap sphere = sphere_volume({{0.5, 0.25, -0.125}, 8.7, 2.5}, -2, 1, 0.05f, true);
  expect_identical(marching_cubes(sphere), marching_cubes(sphere));
}

}  // namespace
