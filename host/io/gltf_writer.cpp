#include "host/io/gltf_writer.h"

#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

#include "host/io/gltf_builder.h"
#include "host/io/mesh_arrays.h"
#include "host/version.h"

namespace semfuse::host {
namespace {

constexpr double kUnitTolerance = 1e-4;

void check_mesh(const std::filesystem::path& path, const engine::TriangleMesh& mesh) {
  try {
    check_mesh_arrays(mesh);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path.string() + ": cannot write glTF: " + e.what());
  }
}

}  // namespace

std::vector<float> unit_normals(const engine::TriangleMesh& mesh, size_t* repaired) {
  std::vector<float> normals = mesh.normals;
  const size_t nv = normals.size() / 3;
  std::vector<bool> bad(nv, false);
  size_t bad_count = 0;
  for (size_t v = 0; v < nv; ++v) {
    const double x = normals[3 * v], y = normals[3 * v + 1], z = normals[3 * v + 2];
    const double len = std::sqrt(x * x + y * y + z * z);
    if (!std::isfinite(len) || std::fabs(len - 1.0) > kUnitTolerance) {
      bad[v] = true;
      ++bad_count;
    }
  }
  if (repaired) *repaired = bad_count;
  if (bad_count == 0) return normals;

  // Area-weighted face normals (the cross product's length is twice the
  // area) summed at the vertices that need them.
  std::vector<double> sum(3 * nv, 0.0);
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
    if (!bad[a] && !bad[b] && !bad[c]) continue;
    const float* pa = &mesh.positions[3 * a];
    const float* pb = &mesh.positions[3 * b];
    const float* pc = &mesh.positions[3 * c];
    const double e1[3] = {double(pb[0]) - pa[0], double(pb[1]) - pa[1], double(pb[2]) - pa[2]};
    const double e2[3] = {double(pc[0]) - pa[0], double(pc[1]) - pa[1], double(pc[2]) - pa[2]};
    const double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (uint32_t v : {a, b, c}) {
      for (int k = 0; k < 3; ++k) sum[3 * v + k] += n[k];
    }
  }
  for (size_t v = 0; v < nv; ++v) {
    if (!bad[v]) continue;
    const double* s = &sum[3 * v];
    const double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if (std::isfinite(len) && len > 0.0) {
      for (int k = 0; k < 3; ++k) normals[3 * v + k] = static_cast<float>(s[k] / len);
    } else {
      normals[3 * v] = 0.0f;
      normals[3 * v + 1] = 0.0f;
      normals[3 * v + 2] = 1.0f;
    }
  }
  return normals;
}

void write_glb(const std::filesystem::path& path, const engine::TriangleMesh& mesh, const nlohmann::json& extras) {
  check_mesh(path, mesh);
  try {
    GltfBuilder gltf(std::string("semfuse ") + kVersion);
    gltf.set_asset_extras(extras);
    if (mesh.triangle_count() > 0) {
      GltfBuilder::Primitive primitive;
      primitive.attributes["POSITION"] = gltf.add_attribute("POSITION", std::span(mesh.positions), 3, true);
      if (!mesh.normals.empty()) {
        const std::vector<float> normals = unit_normals(mesh);
        primitive.attributes["NORMAL"] = gltf.add_attribute("NORMAL", std::span(normals), 3, false);
      }
      if (!mesh.colors.empty()) {
        primitive.attributes["COLOR_0"] = gltf.add_attribute("COLOR_0", std::span(mesh.colors), 3, true);
      }
      primitive.indices = gltf.add_indices(mesh.indices, mesh.vertex_count());
      primitive.material = gltf.add_vertex_color_material("vertex colour");
      gltf.add_mesh_node("mesh", {primitive});
    }
    gltf.write(path);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path.string() + ": cannot write glTF: " + e.what());
  }
}

}  // namespace semfuse::host
