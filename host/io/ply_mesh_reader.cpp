#include "host/io/ply_mesh_reader.h"

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "host/scan/ply_reader.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

namespace fs = std::filesystem;

bool is_real(PlyType t) { return t == PlyType::Float32 || t == PlyType::Float64; }

// A property as its header line declares it: "float x", "list uchar uint vertex_indices".
std::string declaration(const PlyProperty& p) {
  if (p.is_list) return std::string("list ") + ply_type_name(p.count_type) + " " + ply_type_name(p.type) + " " + p.name;
  return std::string(ply_type_name(p.type)) + " " + p.name;
}

class MeshPlyReader {
 public:
  explicit MeshPlyReader(const fs::path& path) : file_(path) {}

  engine::TriangleMesh read(VertexLabels* labels) {
    if (labels) *labels = {};
    check_layout();
    PlyRequest request = {{"vertex", {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "label", "confidence"}}};
    if (face_ && !face_->properties.empty()) request["face"] = {face_->properties[0].name};
    const PlyContents contents = file_.decode(request);

    const size_t nv = vertex_->count;
    engine::TriangleMesh mesh;
    mesh.positions = floats(contents, {"x", "y", "z"}, nv);
    mesh.normals = floats(contents, {"nx", "ny", "nz"}, nv);
    const std::vector<const std::vector<double>*> rgb = columns(contents, {"red", "green", "blue"});
    if (!rgb.empty()) {
      mesh.colors.resize(3 * nv);
      // uchar columns (check_layout), so every value is a byte.
      for (size_t v = 0; v < nv; ++v) {
        for (size_t k = 0; k < 3; ++k) mesh.colors[3 * v + k] = static_cast<uint8_t>((*rgb[k])[v]);
      }
    }
    if (labels) {
      if (const std::vector<double>* label = column(contents, "vertex", "label")) {
        labels->ids.resize(nv);
        for (size_t v = 0; v < nv; ++v) {
          const double id = (*label)[v];
          if (id < 0 || id > 65535) {
            fail("vertex " + std::to_string(v) + ": label " + std::to_string(static_cast<long long>(id)) +
                 " is not 0..65535");
          }
          labels->ids[v] = static_cast<uint16_t>(id);
        }
      }
      if (const std::vector<double>* confidence = column(contents, "vertex", "confidence")) {
        labels->confidences.assign(confidence->begin(), confidence->end());
      }
    }
    if (face_ && face_->count > 0) {
      mesh.indices = triangles(contents.lists.at("face").at(face_->properties[0].name), nv);
    }
    return mesh;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw ScanError(file_.path().string() + ": " + what); }

  // What this reader takes, checked on the header before any data is
  // decoded: a vertex element and then at most a face element, vertex
  // properties of the types a mesh's arrays hold, faces as one index list.
  void check_layout() {
    const PlyHeader& header = file_.header();
    if (header.ascii) fail("only binary little-endian PLY is supported");
    for (size_t i = 0; i < header.elements.size(); ++i) {
      const std::string& name = header.elements[i].name;
      if (i > 1 || name != (i == 0 ? "vertex" : "face")) {
        fail("unsupported element '" + name + "': only vertex, then face, are read");
      }
    }
    vertex_ = header.find("vertex");
    face_ = header.find("face");

    if (face_ && (face_->count > 0 || !face_->properties.empty())) {
      const std::vector<PlyProperty>& p = face_->properties;
      const bool index_list = p.size() == 1 && p[0].is_list &&
                              (p[0].count_type == PlyType::UInt8 || p[0].count_type == PlyType::Int8) &&
                              (p[0].type == PlyType::UInt32 || p[0].type == PlyType::Int32);
      if (!index_list) {
        std::string found;
        for (const PlyProperty& property : p) {
          found += (found.empty() ? "'property " : ", 'property ") + declaration(property) + "'";
        }
        fail("faces must be one list of uchar count and int or uint indices, found " +
             (found.empty() ? "no property" : found));
      }
    }

    auto property = [&](const char* name) { return vertex_ ? vertex_->find(name) : nullptr; };
    if (vertex_) {
      for (const PlyProperty& p : vertex_->properties) {
        if (p.is_list) fail("list property " + p.name + " on vertices is not supported");
      }
    }
    if (!property("x") || !property("y") || !property("z")) fail("vertices need x y z");
    // Coordinates and normals may be float or double (Open3D writes double).
    for (const char* name : {"x", "y", "z", "nx", "ny", "nz", "confidence"}) {
      if (const PlyProperty* p = property(name); p && !is_real(p->type)) {
        fail("vertex property " + std::string(name) + " of type " + ply_type_name(p->type) +
             " where a real was expected");
      }
    }
    for (const char* name : {"red", "green", "blue"}) {
      if (const PlyProperty* p = property(name); p && p->type != PlyType::UInt8) {
        fail("vertex property " + std::string(name) + " of type " + ply_type_name(p->type) + ", expected uchar");
      }
    }
    if (const PlyProperty* label = property("label"); label && is_real(label->type)) {
      fail("vertex property label of type " + std::string(ply_type_name(label->type)) + ", expected an integer type");
    }
  }

  static const std::vector<double>* column(const PlyContents& c, const std::string& element, const std::string& name) {
    const auto e = c.scalars.find(element);
    if (e == c.scalars.end()) return nullptr;
    const auto p = e->second.find(name);
    return p == e->second.end() ? nullptr : &p->second;
  }

  // The vertex columns `names`, or none unless the file has them all.
  static std::vector<const std::vector<double>*> columns(const PlyContents& c,
                                                         std::initializer_list<const char*> names) {
    std::vector<const std::vector<double>*> found;
    for (const char* name : names) {
      const std::vector<double>* values = column(c, "vertex", name);
      if (!values) return {};
      found.push_back(values);
    }
    return found;
  }

  // Interleaved x y z (or nx ny nz) per vertex; empty unless the file has all three.
  static std::vector<float> floats(const PlyContents& c, std::initializer_list<const char*> names, size_t nv) {
    const std::vector<const std::vector<double>*> xyz = columns(c, names);
    std::vector<float> out;
    if (xyz.empty()) return out;
    out.resize(3 * nv);
    for (size_t v = 0; v < nv; ++v) {
      for (size_t k = 0; k < 3; ++k) out[3 * v + k] = static_cast<float>((*xyz[k])[v]);
    }
    return out;
  }

  std::vector<uint32_t> triangles(const PlyList& list, size_t nv) const {
    const size_t nf = face_->count;
    std::vector<uint32_t> indices;
    indices.reserve(3 * nf);
    for (size_t f = 0; f < nf; ++f) {
      const size_t n = list.offsets[f + 1] - list.offsets[f];
      if (n != 3) {
        fail("face " + std::to_string(f) + " has " + std::to_string(n) + " vertices; faces must be triangles");
      }
      for (size_t k = 0; k < 3; ++k) {
        const double i = list.items[list.offsets[f] + k];
        if (i < 0 || i >= static_cast<double>(nv)) {
          fail("face " + std::to_string(f) + ": index " + std::to_string(static_cast<long long>(i)) +
               " out of range (" + std::to_string(nv) + " vertices)");
        }
        indices.push_back(static_cast<uint32_t>(i));
      }
    }
    return indices;
  }

  PlyFile file_;
  const PlyElement* vertex_ = nullptr;
  const PlyElement* face_ = nullptr;
};

}  // namespace

engine::TriangleMesh read_ply(const std::filesystem::path& path, VertexLabels* labels) {
  return MeshPlyReader(path).read(labels);
}

}  // namespace semfuse::host
