#include "host/io/ply_writer.h"

#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/io/atomic_file.h"

namespace semfuse::host {

void write_ply(const std::filesystem::path& path, const engine::TriangleMesh& mesh) {
  const size_t nv = mesh.vertex_count(), nf = mesh.triangle_count();
  AtomicFile file(path);
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by semfuse\n"
         << "element vertex " << nv << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property float nx\nproperty float ny\nproperty float nz\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
         << "element face " << nf << "\n"
         << "property list uchar uint vertex_indices\nend_header\n";
  const std::string h = header.str();
  file.stream().write(h.data(), static_cast<std::streamsize>(h.size()));

  constexpr size_t kVertexBytes = 6 * sizeof(float) + 3;
  constexpr size_t kFaceBytes = 1 + 3 * sizeof(uint32_t);
  std::vector<char> buffer;
  buffer.reserve(std::max(nv * kVertexBytes, nf * kFaceBytes));
  buffer.resize(nv * kVertexBytes);
  for (size_t v = 0; v < nv; ++v) {
    char* p = &buffer[v * kVertexBytes];
    std::memcpy(p, &mesh.positions[3 * v], 3 * sizeof(float));
    const float zero[3] = {0, 0, 0};
    std::memcpy(p + 12, mesh.normals.empty() ? zero : &mesh.normals[3 * v], 3 * sizeof(float));
    const uint8_t grey[3] = {200, 200, 200};
    std::memcpy(p + 24, mesh.colors.empty() ? grey : &mesh.colors[3 * v], 3);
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

engine::TriangleMesh read_ply(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::string line;
  std::getline(in, line);
  if (line != "ply") throw std::runtime_error(path.string() + ": not a PLY file");
  size_t nv = 0, nf = 0;
  std::vector<std::pair<std::string, std::string>> vertex_props;  // type, name
  std::string current;
  bool binary_le = false;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string word;
    s >> word;
    if (word == "format") {
      std::string fmt;
      s >> fmt;
      binary_le = fmt == "binary_little_endian";
    } else if (word == "element") {
      size_t n;
      s >> current >> n;
      if (current == "vertex") nv = n;
      if (current == "face") nf = n;
    } else if (word == "property" && current == "vertex") {
      std::string type, name;
      s >> type >> name;
      vertex_props.emplace_back(type, name);
    } else if (word == "end_header") {
      break;
    }
  }
  if (!binary_le) throw std::runtime_error(path.string() + ": only binary little-endian PLY is supported");
  std::map<std::string, size_t> size_of = {{"float", 4}, {"uchar", 1}, {"uint8", 1}, {"float32", 4},
                                           {"int", 4},   {"uint", 4},  {"double", 8}};
  size_t stride = 0;
  std::map<std::string, std::pair<size_t, std::string>> offset;  // name -> (offset, type)
  for (const auto& [type, name] : vertex_props) {
    if (!size_of.count(type)) throw std::runtime_error(path.string() + ": unsupported vertex property type " + type);
    offset[name] = {stride, type};
    stride += size_of[type];
  }
  if (!offset.count("x") || !offset.count("y") || !offset.count("z")) {
    throw std::runtime_error(path.string() + ": vertices need x y z");
  }
  // Coordinates and normals may be float or double (Open3D writes double).
  auto read_real = [&](const char* p, const std::pair<size_t, std::string>& at) -> float {
    if (at.second == "double") {
      double d;
      std::memcpy(&d, p + at.first, 8);
      return static_cast<float>(d);
    }
    if (at.second != "float" && at.second != "float32") {
      throw std::runtime_error(path.string() + ": vertex property of type " + at.second + " where a real was expected");
    }
    float f;
    std::memcpy(&f, p + at.first, 4);
    return f;
  };
  engine::TriangleMesh mesh;
  std::vector<char> data(nv * stride);
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (!in) throw std::runtime_error(path.string() + ": truncated vertex data");
  const bool has_normals = offset.count("nx"), has_colors = offset.count("red");
  for (size_t v = 0; v < nv; ++v) {
    const char* p = &data[v * stride];
    for (const char* n : {"x", "y", "z"}) mesh.positions.push_back(read_real(p, offset[n]));
    if (has_normals) {
      for (const char* n : {"nx", "ny", "nz"}) mesh.normals.push_back(read_real(p, offset[n]));
    }
    if (has_colors) {
      for (const char* n : {"red", "green", "blue"}) mesh.colors.push_back(static_cast<uint8_t>(p[offset[n].first]));
    }
  }
  for (size_t f = 0; f < nf; ++f) {
    uint8_t count = 0;
    in.read(reinterpret_cast<char*>(&count), 1);
    if (!in || count != 3) throw std::runtime_error(path.string() + ": faces must be triangles");
    uint32_t idx[3];
    in.read(reinterpret_cast<char*>(idx), sizeof(idx));
    if (!in) throw std::runtime_error(path.string() + ": truncated face data");
    for (uint32_t i : idx) {
      if (i >= nv) throw std::runtime_error(path.string() + ": face index out of range");
      mesh.indices.push_back(i);
    }
  }
  return mesh;
}

}  // namespace semfuse::host
