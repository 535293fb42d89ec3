#pragma once
// The CRF held to a run's memory budget (docs/design.md, "Memory budget"):
// the mesh it refines and the CRF's host arrays (engine::crf_host_bytes)
// are checked against the budget before the CRF starts, and for as long as
// the guard lives the device holds at most what the budget leaves beside
// them (vk::Context's memory limit: an allocation past it is refused before
// it is made, naming the buffer).

#include <cstdint>
#include <optional>

#include "engine/mesh/triangle_mesh.h"
#include "engine/vk/context.h"
#include "host/runtime/memory_budget.h"

namespace semfuse::host {

// The bytes of the mesh's arrays.
uint64_t mesh_bytes(const engine::TriangleMesh& mesh);

class CrfMemoryGuard {
 public:
  // Throws MemoryBudgetError when the mesh and the CRF's host arrays alone
  // are over `budget`.
  CrfMemoryGuard(engine::vk::Context& context, const MemoryBudget& budget, const engine::TriangleMesh& mesh);

 private:
  std::optional<engine::vk::ScopedMemoryLimit> limit_;
};

}  // namespace semfuse::host
