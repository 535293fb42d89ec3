#include "tests/reference/marching_cubes_reference.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include "engine/mesh/mc_table.h"

namespace semfuse::reference {
namespace {

using Coord = std::array<int, 3>;

Coord offset(Coord g, int axis, int step) {
  g[axis] += step;
  return g;
}

const Voxel* observed(const BlockMap& volume, const Coord& g) {
  const Voxel* v = volume.voxel(g[0], g[1], g[2]);
  return (v != nullptr && v->weight > 0.0f) ? v : nullptr;
}

bool is_inside(const Voxel& v) { return v.tsdf < 0.0f; }

bool cube_complete(const BlockMap& volume, const Coord& origin) {
  for (int c = 0; c < 8; ++c) {
    const Coord g{origin[0] + (c & 1), origin[1] + ((c >> 1) & 1), origin[2] + ((c >> 2) & 1)};
    if (observed(volume, g) == nullptr) return false;
  }
  return true;
}

bool edge_has_vertex(const BlockMap& volume, const Coord& v, int axis) {
  const Voxel* a = observed(volume, v);
  const Voxel* b = observed(volume, offset(v, axis, 1));
  if (a == nullptr || b == nullptr || is_inside(*a) == is_inside(*b)) return false;
  const int first = (axis == 0) ? 1 : 0;
  const int second = (axis == 2) ? 1 : 2;
  for (int db = 0; db < 2; ++db)
    for (int dc = 0; dc < 2; ++dc)
      if (cube_complete(volume, offset(offset(v, first, -db), second, -dc))) return true;
  return false;
}

// Finite-difference gradient of the tsdf at an observed voxel, D_k(w).
std::array<float, 3> gradient(const BlockMap& volume, const Coord& w) {
  const float f = observed(volume, w)->tsdf;
  std::array<float, 3> d{0.0f, 0.0f, 0.0f};
  for (int k = 0; k < 3; ++k) {
    const Voxel* plus = observed(volume, offset(w, k, 1));
    const Voxel* minus = observed(volume, offset(w, k, -1));
    if (plus != nullptr && minus != nullptr) {
      d[k] = plus->tsdf - minus->tsdf;
    } else if (plus != nullptr) {
      d[k] = 2.0f * (plus->tsdf - f);
    } else if (minus != nullptr) {
      d[k] = 2.0f * (f - minus->tsdf);
    }
  }
  return d;
}

uint8_t lerp_channel(uint8_t a, uint8_t b, float t) {
  const float ca = static_cast<float>(a), cb = static_cast<float>(b);
  const float c = std::nearbyint(ca + t * (cb - ca));  // default rounding: ties to even
  return static_cast<uint8_t>(std::clamp(c, 0.0f, 255.0f));
}

void emit_vertex(const BlockMap& volume, const Coord& v, int axis, engine::TriangleMesh& mesh) {
  const Coord w = offset(v, axis, 1);
  const Voxel& va = *observed(volume, v);
  const Voxel& vb = *observed(volume, w);
  const float fa = va.tsdf, fb = vb.tsdf;
  const float t = fa / (fa - fb);

  for (int i = 0; i < 3; ++i) {
    const float g = static_cast<float>(v[i]);
    mesh.positions.push_back((i == axis ? g + t : g) * volume.voxel_size);
  }

  const std::array<float, 3> da = gradient(volume, v), db = gradient(volume, w);
  std::array<float, 3> n{};
  for (int i = 0; i < 3; ++i) n[i] = (1.0f - t) * da[i] + t * db[i];
  const float len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  if (len2 < 1e-20f) {
    n = {0.0f, 0.0f, 0.0f};
    n[axis] = (fb - fa > 0.0f) ? 1.0f : -1.0f;
  } else {
    const float len = std::sqrt(len2);
    for (float& x : n) x = x / len;
  }
  mesh.normals.insert(mesh.normals.end(), n.begin(), n.end());

  for (int i = 0; i < 3; ++i) mesh.colors.push_back(lerp_channel(va.color[i], vb.color[i], t));
}

// Calls fn(global voxel coordinate) for every voxel of every block, in mesh order.
template <typename Fn>
void for_each_voxel(const BlockMap& volume, Fn&& fn) {
  for (const auto& [block, voxels] : volume.blocks) {
    (void)voxels;
    for (int z = 0; z < kSignedBlockSide; ++z)
      for (int y = 0; y < kSignedBlockSide; ++y)
        for (int x = 0; x < kSignedBlockSide; ++x)
          fn(Coord{block.x * kSignedBlockSide + x, block.y * kSignedBlockSide + y,
                   block.z * kSignedBlockSide + z});
  }
}

}  // namespace

engine::TriangleMesh marching_cubes(const BlockMap& volume) {
  engine::TriangleMesh mesh;
  // (owner voxel x, y, z, axis) -> vertex index.
  std::map<std::array<int, 4>, uint32_t> vertex_of_edge;

  for_each_voxel(volume, [&](const Coord& v) {
    for (int axis = 0; axis < 3; ++axis) {
      if (!edge_has_vertex(volume, v, axis)) continue;
      vertex_of_edge[{v[0], v[1], v[2], axis}] = static_cast<uint32_t>(mesh.vertex_count());
      emit_vertex(volume, v, axis, mesh);
    }
  });

  const auto& edges = engine::mc_edges();
  const auto& cases = engine::mc_cases();
  for_each_voxel(volume, [&](const Coord& v) {
    if (!cube_complete(volume, v)) return;
    int config = 0;
    for (int c = 0; c < 8; ++c) {
      const Coord g{v[0] + (c & 1), v[1] + ((c >> 1) & 1), v[2] + ((c >> 2) & 1)};
      if (is_inside(*observed(volume, g))) config |= 1 << c;
    }
    const engine::McCase& mc = cases[config];
    for (int i = 0; i < 3 * mc.triangle_count; ++i) {
      const engine::McEdge& e = edges[mc.edges[i]];
      const std::array<int, 4> key{v[0] + e.dx, v[1] + e.dy, v[2] + e.dz, e.axis};
      auto it = vertex_of_edge.find(key);
      if (it == vertex_of_edge.end())
        throw std::logic_error("marching_cubes reference: cube at (" + std::to_string(v[0]) + ", " +
                               std::to_string(v[1]) + ", " + std::to_string(v[2]) + "), case " +
                               std::to_string(config) + " uses edge " + std::to_string(mc.edges[i]) +
                               " that has no vertex");
      mesh.indices.push_back(it->second);
    }
  });
  return mesh;
}

}  // namespace semfuse::reference
