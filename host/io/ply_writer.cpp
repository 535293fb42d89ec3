#include "host/io/ply_writer.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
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

// The PLY scalar types, by both spellings the format allows.
struct ScalarType {
  size_t bytes;
  bool is_float;
  bool is_signed;
};

std::optional<ScalarType> scalar_type(const std::string& name) {
  static const std::map<std::string, ScalarType> types = {
      {"char", {1, false, true}},   {"int8", {1, false, true}},     {"uchar", {1, false, false}},
      {"uint8", {1, false, false}}, {"short", {2, false, true}},    {"int16", {2, false, true}},
      {"ushort", {2, false, false}}, {"uint16", {2, false, false}}, {"int", {4, false, true}},
      {"int32", {4, false, true}},  {"uint", {4, false, false}},    {"uint32", {4, false, false}},
      {"float", {4, true, true}},   {"float32", {4, true, true}},   {"double", {8, true, true}},
      {"float64", {8, true, true}}};
  const auto it = types.find(name);
  if (it == types.end()) return std::nullopt;
  return it->second;
}

struct Column {
  size_t offset = 0;
  std::string type_name;
  ScalarType type{};
};

// A column's value at record p, exact for every PLY type (double holds all).
double column_value(const char* p, const Column& c) {
  const char* q = p + c.offset;
  if (c.type.is_float) {
    if (c.type.bytes == 8) {
      double d;
      std::memcpy(&d, q, 8);
      return d;
    }
    float f;
    std::memcpy(&f, q, 4);
    return f;
  }
  switch (c.type.bytes) {
    case 1: return c.type.is_signed ? double(static_cast<int8_t>(*q)) : double(static_cast<uint8_t>(*q));
    case 2: {
      uint16_t u;
      std::memcpy(&u, q, 2);
      return c.type.is_signed ? double(static_cast<int16_t>(u)) : double(u);
    }
    default: {
      uint32_t u;
      std::memcpy(&u, q, 4);
      return c.type.is_signed ? double(static_cast<int32_t>(u)) : double(u);
    }
  }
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

engine::TriangleMesh read_ply(const std::filesystem::path& path, VertexLabels* labels) {
  auto fail = [&](const std::string& what) -> void { throw std::runtime_error(path.string() + ": " + what); };
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open");
  std::string line;
  std::getline(in, line);
  if (line != "ply") fail("not a PLY file");
  size_t nv = 0, nf = 0;
  std::vector<std::pair<std::string, std::string>> vertex_props;  // type, name
  std::vector<std::string> elements;
  std::string face_list;  // the face element's property line, words after "property"
  size_t face_props = 0;
  bool binary_le = false, ended = false;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string word;
    s >> word;
    if (word == "format") {
      std::string fmt;
      s >> fmt;
      binary_le = fmt == "binary_little_endian";
    } else if (word == "element") {
      std::string name;
      size_t n = 0;
      if (!(s >> name >> n)) fail("bad PLY header line: " + line);
      elements.push_back(name);
      if (name == "vertex") nv = n;
      if (name == "face") nf = n;
    } else if (word == "property" && !elements.empty() && elements.back() == "vertex") {
      std::string type, name;
      s >> type >> name;
      if (type == "list") fail("list property " + name + " on vertices is not supported");
      vertex_props.emplace_back(type, name);
    } else if (word == "property" && !elements.empty() && elements.back() == "face") {
      ++face_props;
      std::getline(s >> std::ws, face_list);
    } else if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) fail("no end_header: not a complete PLY header");
  if (!binary_le) fail("only binary little-endian PLY is supported");
  // Records are read at fixed offsets, so nothing but a vertex element and
  // then a face element of triangles may come.
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i] != (i == 0 ? "vertex" : "face") || i > 1) {
      fail("unsupported element '" + elements[i] + "': only vertex, then face, are read");
    }
  }
  if (nf > 0 || face_props > 0) {
    std::istringstream words(face_list);
    std::string list, count_type, item_type, name;
    words >> list >> count_type >> item_type >> name;
    const auto count = scalar_type(count_type), item = scalar_type(item_type);
    if (face_props != 1 || list != "list" || !count || count->bytes != 1 || count->is_float || !item ||
        item->bytes != 4 || item->is_float) {
      fail("faces must be one list of uchar count and int or uint indices, found 'property " + face_list + "'");
    }
  }

  size_t stride = 0;
  std::map<std::string, Column> columns;
  for (const auto& [type, name] : vertex_props) {
    const auto t = scalar_type(type);
    if (!t) fail("unsupported vertex property type " + type);
    columns[name] = {stride, type, *t};
    stride += t->bytes;
  }
  auto find = [&](const char* name) -> const Column* {
    const auto it = columns.find(name);
    return it == columns.end() ? nullptr : &it->second;
  };
  if (!find("x") || !find("y") || !find("z")) fail("vertices need x y z");
  // Coordinates and normals may be float or double (Open3D writes double).
  for (const char* n : {"x", "y", "z", "nx", "ny", "nz", "confidence"}) {
    if (const Column* c = find(n); c && !c->type.is_float) fail("vertex property " + std::string(n) + " of type " + c->type_name + " where a real was expected");
  }
  for (const char* n : {"red", "green", "blue"}) {
    if (const Column* c = find(n); c && c->type_name != "uchar" && c->type_name != "uint8") {
      fail("vertex property " + std::string(n) + " of type " + c->type_name + ", expected uchar");
    }
  }
  const Column* label = find("label");
  if (label && label->type.is_float) fail("vertex property label of type " + label->type_name + ", expected an integer type");

  engine::TriangleMesh mesh;
  std::vector<char> data(nv * stride);
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  if (!in) fail("truncated vertex data");
  const bool has_normals = find("nx") && find("ny") && find("nz");
  const bool has_colors = find("red") && find("green") && find("blue");
  const Column* confidence = find("confidence");
  mesh.positions.reserve(3 * nv);
  if (labels) *labels = {};
  for (size_t v = 0; v < nv; ++v) {
    const char* p = &data[v * stride];
    for (const char* n : {"x", "y", "z"}) mesh.positions.push_back(static_cast<float>(column_value(p, *find(n))));
    if (has_normals) {
      for (const char* n : {"nx", "ny", "nz"}) mesh.normals.push_back(static_cast<float>(column_value(p, *find(n))));
    }
    if (has_colors) {
      for (const char* n : {"red", "green", "blue"}) mesh.colors.push_back(static_cast<uint8_t>(p[find(n)->offset]));
    }
    if (labels && label) {
      const double id = column_value(p, *label);
      if (id < 0 || id > 65535) fail("vertex " + std::to_string(v) + ": label " + std::to_string(static_cast<long long>(id)) + " is not 0..65535");
      labels->ids.push_back(static_cast<uint16_t>(id));
    }
    if (labels && confidence) labels->confidences.push_back(static_cast<float>(column_value(p, *confidence)));
  }
  mesh.indices.reserve(3 * nf);
  for (size_t f = 0; f < nf; ++f) {
    uint8_t count = 0;
    in.read(reinterpret_cast<char*>(&count), 1);
    if (!in) fail("truncated face data");
    if (count != 3) fail("face " + std::to_string(f) + " has " + std::to_string(count) + " vertices; faces must be triangles");
    uint32_t idx[3];
    in.read(reinterpret_cast<char*>(idx), sizeof(idx));
    if (!in) fail("truncated face data");
    for (uint32_t i : idx) {
      if (i >= nv) fail("face " + std::to_string(f) + ": index " + std::to_string(i) + " out of range (" + std::to_string(nv) + " vertices)");
      mesh.indices.push_back(i);
    }
  }
  return mesh;
}

}  // namespace semfuse::host
