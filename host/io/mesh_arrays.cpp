#include "host/io/mesh_arrays.h"

#include <stdexcept>
#include <string>

namespace semfuse::host {

void check_mesh_arrays(const engine::TriangleMesh& mesh) {
  const size_t nv = mesh.vertex_count();
  if (mesh.positions.size() % 3 != 0) throw std::invalid_argument("positions are not a whole number of xyz triples");
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size()) {
    throw std::invalid_argument("normals and positions differ in count");
  }
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.positions.size()) {
    throw std::invalid_argument("colours and positions differ in count");
  }
  if (mesh.indices.size() % 3 != 0) throw std::invalid_argument("indices are not a whole number of triangles");
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= nv) {
      throw std::invalid_argument("triangle " + std::to_string(i / 3) + " refers to vertex " +
                                  std::to_string(mesh.indices[i]) + " of " + std::to_string(nv));
    }
  }
}

}  // namespace semfuse::host
