#include "host/crf/crf_memory.h"

#include <algorithm>

#include "engine/crf/dense_crf.h"
#include "engine/vk/error.h"

namespace semfuse::host {
namespace {

constexpr const char* kRemedy = "raise --max-memory, or refine a smaller mesh (reconstruct with a larger voxel size)";

template <typename T>
uint64_t bytes_of(const std::vector<T>& v) {
  return uint64_t(v.size()) * sizeof(T);
}

}  // namespace

uint64_t mesh_bytes(const engine::TriangleMesh& mesh) {
  return bytes_of(mesh.positions) + bytes_of(mesh.normals) + bytes_of(mesh.colors) + bytes_of(mesh.indices) +
         bytes_of(mesh.class_confidences) + bytes_of(mesh.reliability);
}

CrfMemoryGuard::CrfMemoryGuard(engine::vk::Context& context, const MemoryBudget& budget,
                               const engine::TriangleMesh& mesh) {
  const uint64_t n = mesh.vertex_count(), held = mesh_bytes(mesh);
  const uint64_t arrays = engine::crf_host_bytes(n, mesh.class_count);
  budget.require("the CRF on " + std::to_string(n) + " vertices", held + arrays,
                 "the mesh " + engine::vk::mib_text(held) + ", the CRF's host arrays " +
                     engine::vk::mib_text(arrays) + " at " + std::to_string(mesh.class_count) +
                     " classes; its device buffers come on top",
                 kRemedy);
  limit_.emplace(context, std::max<uint64_t>(1, budget.bytes() - held - arrays),
                 "(what the memory budget of " + budget.describe() +
                     " leaves the CRF's device buffers beside the mesh and its host arrays); " + kRemedy);
}

}  // namespace semfuse::host
