// The meshes read from PLY on top of host/scan/ply_reader: read_ply
// (host/io/ply_mesh_reader.h: semfuse's mesh.ply, with labels) and the
// ScanNet ground-truth meshes (host/scan/scannet_annotations.h).
#include "fuzz_support.h"
#include "host/io/ply_mesh_reader.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_annotations.h"
#include "mesh_checks.h"

using namespace semfuse;

namespace {

void check_scannet(const host::ScanNetMesh& m, size_t labels) {
  const size_t n = m.vertex_count();
  if (m.positions.size() % 3 || m.indices.size() % 3) fuzz::finding("ScanNet mesh arrays are not whole vertices");
  if (!m.colors.empty() && m.colors.size() != 4 * n) fuzz::finding("ScanNet colours are not one RGBA per vertex");
  for (uint32_t i : m.indices) {
    if (i >= n) fuzz::finding("ScanNet mesh index " + std::to_string(i) + " past its " + std::to_string(n) + " vertices");
  }
  if (labels != SIZE_MAX && labels != n) fuzz::finding("ScanNet labels are not one per vertex");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.ply", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    host::VertexLabels labels;
    const engine::TriangleMesh mesh = host::read_ply(path, &labels);
    fuzz::check_mesh(mesh, &labels, "read_ply");
  });
  fuzz::expect_clean<host::ScanError>(path.string(),
                                      [&] { check_scannet(host::read_scannet_mesh_ply(path), SIZE_MAX); });
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    const host::ScanNetLabeledMesh m = host::read_scannet_labels_ply(path);
    check_scannet(m.mesh, m.labels.size());
    for (uint16_t l : m.labels) {
      if (l > 40) fuzz::finding("a ScanNet label above 40 was accepted");
    }
  });
  return 0;
}
