#include "host/io/ply_writer.h"

#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/io/mesh_arrays.h"
#include "host/runtime/atomic_file.h"

namespace semfuse::host {
namespace {

[[noreturn]] void write_error(const std::filesystem::path& path, const std::string& what) {
  throw std::runtime_error(path.string() + ": cannot write PLY: " + what);
}

void check_arrays(const std::filesystem::path& path, const engine::TriangleMesh& mesh) {
  try {
    check_mesh_arrays(mesh);
  } catch (const std::invalid_argument& e) {
    write_error(path, e.what());
  }
}

// One writer for both layouts, so the plain file stays byte for byte what it
// was and the labelled one differs only by its two extra columns.
// `colors`: 3 per vertex, or null for grey; `labels`: null for a plain mesh.
void write_mesh_ply(const std::filesystem::path& path, const engine::TriangleMesh& mesh, const uint8_t* colors,
                    const VertexLabels* labels) {
  const size_t nv = mesh.vertex_count(), nf = mesh.triangle_count();
  AtomicFile file(path);
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by semfuse\n"
         << "element vertex " << nv << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property float nx\nproperty float ny\nproperty float nz\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (labels) header << "property ushort label\nproperty float confidence\n";
  header << "element face " << nf << "\n"
         << "property list uchar uint vertex_indices\nend_header\n";
  const std::string h = header.str();
  file.stream().write(h.data(), static_cast<std::streamsize>(h.size()));

  const size_t vertex_bytes = 6 * sizeof(float) + 3 + (labels ? sizeof(uint16_t) + sizeof(float) : 0);
  constexpr size_t kFaceBytes = 1 + 3 * sizeof(uint32_t);
  std::vector<char> buffer;
  buffer.reserve(std::max(nv * vertex_bytes, nf * kFaceBytes));
  buffer.resize(nv * vertex_bytes);
  const float zero[3] = {0, 0, 0};
  const uint8_t grey[3] = {200, 200, 200};
  for (size_t v = 0; v < nv; ++v) {
    char* p = &buffer[v * vertex_bytes];
    std::memcpy(p, &mesh.positions[3 * v], 3 * sizeof(float));
    std::memcpy(p + 12, mesh.normals.empty() ? zero : &mesh.normals[3 * v], 3 * sizeof(float));
    std::memcpy(p + 24, colors ? &colors[3 * v] : grey, 3);
    if (labels) {
      std::memcpy(p + 27, &labels->ids[v], sizeof(uint16_t));
      std::memcpy(p + 29, &labels->confidences[v], sizeof(float));
    }
  }
  file.stream().write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  buffer.resize(nf * kFaceBytes);
  for (size_t f = 0; f < nf; ++f) {
    char* p = &buffer[f * kFaceBytes];
    p[0] = 3;
    std::memcpy(p + 1, &mesh.indices[3 * f], 3 * sizeof(uint32_t));
  }
  file.stream().write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  file.commit();
}

}  // namespace

void write_ply(const std::filesystem::path& path, const engine::TriangleMesh& mesh) {
  check_arrays(path, mesh);
  write_mesh_ply(path, mesh, mesh.colors.empty() ? nullptr : mesh.colors.data(), nullptr);
}

void write_labelled_ply(const std::filesystem::path& path, const engine::TriangleMesh& mesh, const ClassSet& classes,
                        ColorMode colors) {
  check_arrays(path, mesh);
  VertexLabels labels;
  std::vector<uint8_t> palette;
  try {
    labels = label_vertices(mesh, classes);
    if (colors == ColorMode::classes) palette = palette_colors(labels.ids, classes);
  } catch (const std::invalid_argument& e) {
    write_error(path, e.what());
  }
  const uint8_t* rgb = colors == ColorMode::classes ? palette.data()
                       : mesh.colors.empty()       ? nullptr
                                                   : mesh.colors.data();
  write_mesh_ply(path, mesh, rgb, &labels);
}

}  // namespace semfuse::host
