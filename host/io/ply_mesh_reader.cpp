#include "host/io/ply_mesh_reader.h"

#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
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
    PlyContents contents = file_.decode(request);

    // The columns come in the file's own types (check_layout fixed which):
    // each is converted or moved into the mesh's arrays in one pass.
    const size_t nv = vertex_->count;
    engine::TriangleMesh mesh;
    mesh.positions = interleaved<float>(columns(contents, {"x", "y", "z"}), nv);
    mesh.normals = interleaved<float>(columns(contents, {"nx", "ny", "nz"}), nv);
    mesh.colors = interleaved<uint8_t>(columns(contents, {"red", "green", "blue"}), nv);  // uchar: every value a byte
    if (labels) {
      if (const PlyColumn* label = column(contents, "vertex", "label")) {
        labels->ids.resize(nv);
        label->visit([&](const auto& values) {
          for (size_t v = 0; v < nv; ++v) {
            const double id = values[v];
            if (id < 0 || id > 65535) {
              fail("vertex " + std::to_string(v) + ": label " + std::to_string(static_cast<long long>(id)) +
                   " is not 0..65535");
            }
            labels->ids[v] = static_cast<uint16_t>(id);
          }
        });
      }
      if (PlyColumn* confidence = column(contents, "vertex", "confidence")) {
        if (std::vector<float>* floats = confidence->get_if<float>()) {
          labels->confidences = std::move(*floats);
        } else {
          confidence->visit([&](const auto& values) { labels->confidences.assign(values.begin(), values.end()); });
        }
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

  static PlyColumn* column(PlyContents& c, const std::string& element, const std::string& name) {
    const auto e = c.scalars.find(element);
    if (e == c.scalars.end()) return nullptr;
    const auto p = e->second.find(name);
    return p == e->second.end() ? nullptr : &p->second;
  }

  // The vertex columns `names`, or none unless the file has them all.
  static std::vector<const PlyColumn*> columns(PlyContents& c, std::initializer_list<const char*> names) {
    std::vector<const PlyColumn*> found;
    for (const char* name : names) {
      const PlyColumn* values = column(c, "vertex", name);
      if (!values) return {};
      found.push_back(values);
    }
    return found;
  }

  // The columns interleaved per vertex as T (x y z, nx ny nz, red green
  // blue); empty when there are none.
  template <typename T>
  static std::vector<T> interleaved(const std::vector<const PlyColumn*>& columns, size_t nv) {
    std::vector<T> out(columns.size() * nv);
    for (size_t k = 0; k < columns.size(); ++k) {
      columns[k]->visit([&](const auto& values) {
        for (size_t v = 0; v < nv; ++v) out[columns.size() * v + k] = static_cast<T>(values[v]);
      });
    }
    return out;
  }

  // The faces' indices, checked face by face (the first fault reported is
  // the first in the file); uint indices are moved out, not copied.
  std::vector<uint32_t> triangles(PlyList& list, size_t nv) const {
    const size_t nf = face_->count;
    list.items.visit([&](const auto& items) {
      for (size_t f = 0; f < nf; ++f) {
        const size_t n = list.offsets[f + 1] - list.offsets[f];
        if (n != 3) {
          fail("face " + std::to_string(f) + " has " + std::to_string(n) + " vertices; faces must be triangles");
        }
        for (size_t k = 0; k < 3; ++k) {
          const double i = items[list.offsets[f] + k];
          if (i < 0 || i >= static_cast<double>(nv)) {
            fail("face " + std::to_string(f) + ": index " + std::to_string(static_cast<long long>(i)) +
                 " out of range (" + std::to_string(nv) + " vertices)");
          }
        }
      }
    });
    // Every face holds 3 indices, so the items are the index array.
    if (std::vector<uint32_t>* indices = list.items.get_if<uint32_t>()) return std::move(*indices);
    return list.items.visit([](const auto& items) { return std::vector<uint32_t>(items.begin(), items.end()); });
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
