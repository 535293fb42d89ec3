#include <algorithm>
#include <cmath>

#include "host/synth/labelled_mesh.h"

namespace semfuse::host::synth {

using Eigen::Vector3f;

namespace {
constexpr float kTwoPi = 6.28318530718f;
}

int MeshBuilder::divisions(float length) const {
  return std::max(1, static_cast<int>(std::ceil(length / max_edge_ - 1e-4f)));
}

uint32_t MeshBuilder::add_vertex(const PartInfo& part, const Vector3f& p, const Vector3f& n) {
  auto& m = mesh_.mesh;
  const uint32_t index = static_cast<uint32_t>(m.vertex_count());
  m.positions.insert(m.positions.end(), {p.x(), p.y(), p.z()});
  m.normals.insert(m.normals.end(), {n.x(), n.y(), n.z()});
  m.colors.insert(m.colors.end(), part.albedo.begin(), part.albedo.end());
  mesh_.labels.push_back(part.label);
  mesh_.instances.push_back(part.instance);
  mesh_.segments.push_back(segment_);
  return index;
}

void MeshBuilder::add_triangle(uint32_t a, uint32_t b, uint32_t c) {
  mesh_.mesh.indices.insert(mesh_.mesh.indices.end(), {a, b, c});
}

void MeshBuilder::add_grid(const PartInfo& part, const Vector3f& origin, const Vector3f& u, const Vector3f& v) {
  const Vector3f normal = u.cross(v).normalized();
  const int nu = divisions(u.norm()), nv = divisions(v.norm());
  const uint32_t first = static_cast<uint32_t>(mesh_.mesh.vertex_count());
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) {
      add_vertex(part, origin + (static_cast<float>(i) / nu) * u + (static_cast<float>(j) / nv) * v, normal);
    }
  }
  const auto at = [&](int i, int j) { return first + static_cast<uint32_t>(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      // Counter-clockwise seen from the normal's side, since u x v = normal.
      add_triangle(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      add_triangle(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  ++segment_;
}

void MeshBuilder::add_box(const PartInfo& part, const Eigen::Isometry3f& pose, const Vector3f& lo, const Vector3f& hi,
                          uint32_t faces, bool inward) {
  const Vector3f d = hi - lo;
  const Eigen::Matrix3f r = pose.linear();
  const auto world = [&](const Vector3f& p) -> Vector3f { return pose * p; };
  // Each face as (origin, u, v) with u x v pointing out of the box.
  struct Face {
    BoxFace bit;
    Vector3f origin, u, v;
  };
  const Face all[6] = {
      {kFacePlusX, {hi.x(), lo.y(), lo.z()}, {0, d.y(), 0}, {0, 0, d.z()}},
      {kFaceMinusX, {lo.x(), lo.y(), lo.z()}, {0, 0, d.z()}, {0, d.y(), 0}},
      {kFacePlusY, {lo.x(), hi.y(), lo.z()}, {0, 0, d.z()}, {d.x(), 0, 0}},
      {kFaceMinusY, {lo.x(), lo.y(), lo.z()}, {d.x(), 0, 0}, {0, 0, d.z()}},
      {kFacePlusZ, {lo.x(), lo.y(), hi.z()}, {d.x(), 0, 0}, {0, d.y(), 0}},
      {kFaceMinusZ, {lo.x(), lo.y(), lo.z()}, {0, d.y(), 0}, {d.x(), 0, 0}},
  };
  for (const Face& f : all) {
    if (!(faces & f.bit)) continue;
    const Vector3f u = r * f.u, v = r * f.v;
    if (inward) {
      add_grid(part, world(f.origin), v, u);
    } else {
      add_grid(part, world(f.origin), u, v);
    }
  }
}

void MeshBuilder::add_cylinder(const PartInfo& part, const Eigen::Isometry3f& pose, const Eigen::Vector2f& centre,
                               float radius, float z0, float z1, bool bottom_cap) {
  const int around = std::max(12, divisions(kTwoPi * radius));
  const int rows = divisions(z1 - z0);
  const auto ring_point = [&](int k, float r, float z) {
    const float a = kTwoPi * static_cast<float>(k % around) / around;
    return Vector3f(centre.x() + r * std::cos(a), centre.y() + r * std::sin(a), z);
  };
  const Eigen::Matrix3f rot = pose.linear();

  // Side: rows x around quads, normals radial.
  uint32_t first = static_cast<uint32_t>(mesh_.mesh.vertex_count());
  for (int j = 0; j <= rows; ++j) {
    const float z = z0 + (z1 - z0) * static_cast<float>(j) / rows;
    for (int k = 0; k <= around; ++k) {
      const Vector3f p = ring_point(k, radius, z);
      const Vector3f n(p.x() - centre.x(), p.y() - centre.y(), 0.0f);
      add_vertex(part, pose * p, rot * n.normalized());
    }
  }
  const auto side = [&](int k, int j) { return first + static_cast<uint32_t>(j * (around + 1) + k); };
  for (int j = 0; j < rows; ++j) {
    for (int k = 0; k < around; ++k) {
      add_triangle(side(k, j), side(k + 1, j), side(k + 1, j + 1));
      add_triangle(side(k, j), side(k + 1, j + 1), side(k, j + 1));
    }
  }
  ++segment_;

  // Caps: concentric rings so no edge exceeds max_edge.
  const auto cap = [&](float z, bool up) {
    const int rings = divisions(radius);
    const Vector3f n = rot * Vector3f(0, 0, up ? 1.0f : -1.0f);
    const uint32_t centre_index = add_vertex(part, pose * Vector3f(centre.x(), centre.y(), z), n);
    const uint32_t ring0 = static_cast<uint32_t>(mesh_.mesh.vertex_count());
    for (int ring = 1; ring <= rings; ++ring) {
      for (int k = 0; k < around; ++k) add_vertex(part, pose * ring_point(k, radius * ring / rings, z), n);
    }
    const auto at = [&](int ring, int k) {  // ring >= 1
      return ring0 + static_cast<uint32_t>((ring - 1) * around + (k % around));
    };
    const auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
      if (up) {
        add_triangle(a, b, c);
      } else {
        add_triangle(a, c, b);
      }
    };
    for (int k = 0; k < around; ++k) tri(centre_index, at(1, k), at(1, k + 1));
    for (int ring = 1; ring < rings; ++ring) {
      for (int k = 0; k < around; ++k) {
        tri(at(ring, k), at(ring + 1, k), at(ring + 1, k + 1));
        tri(at(ring, k), at(ring + 1, k + 1), at(ring, k + 1));
      }
    }
    ++segment_;
  };
  cap(z1, true);
  if (bottom_cap) cap(z0, false);
}

void MeshBuilder::add_folded_sheet(const PartInfo& part, const Eigen::Isometry3f& pose, float width, float z0,
                                   float z1, float amplitude, int folds) {
  const float k = kTwoPi * static_cast<float>(folds) / width;
  // Arc length of the folds bounds the edge length along x.
  const int nx = divisions(width * std::sqrt(1.0f + 0.5f * (amplitude * k) * (amplitude * k)));
  const int nz = divisions(z1 - z0);
  const Eigen::Matrix3f rot = pose.linear();
  for (int side = 0; side < 2; ++side) {
    const float facing = side == 0 ? 1.0f : -1.0f;  // +y side, then -y side
    const uint32_t first = static_cast<uint32_t>(mesh_.mesh.vertex_count());
    for (int j = 0; j <= nz; ++j) {
      const float z = z0 + (z1 - z0) * static_cast<float>(j) / nz;
      for (int i = 0; i <= nx; ++i) {
        const float x = width * static_cast<float>(i) / nx;
        const float y = amplitude * std::sin(k * x);
        // The surface's normal in the x-y plane: perpendicular to (1, y').
        const Vector3f n = facing * Vector3f(-amplitude * k * std::cos(k * x), 1.0f, 0.0f).normalized();
        add_vertex(part, pose * Vector3f(x, y, z), rot * n);
      }
    }
    const auto at = [&](int i, int j) { return first + static_cast<uint32_t>(j * (nx + 1) + i); };
    for (int j = 0; j < nz; ++j) {
      for (int i = 0; i < nx; ++i) {
        // x then z is clockwise seen from +y, so the +y side reverses it.
        if (side == 0) {
          add_triangle(at(i, j), at(i + 1, j + 1), at(i + 1, j));
          add_triangle(at(i, j), at(i, j + 1), at(i + 1, j + 1));
        } else {
          add_triangle(at(i, j), at(i + 1, j), at(i + 1, j + 1));
          add_triangle(at(i, j), at(i + 1, j + 1), at(i, j + 1));
        }
      }
    }
    ++segment_;
  }
}

}  // namespace semfuse::host::synth
