#include "host/io/gltf_reader.h"

#include <tiny_gltf.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

namespace semfuse::host {
namespace {

namespace fs = std::filesystem;

// Meshes carry no images we use; never decode embedded pictures (stb) from
// a file we were handed.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                void*) {
  return true;
}

// One accessor's elements after every index and byte range was checked.
struct Elements {
  const unsigned char* data = nullptr;
  size_t stride = 0;
  size_t count = 0;
  int component_type = 0;
  int components = 0;
  bool normalized = false;

  const unsigned char* at(size_t i) const { return data + i * stride; }
};

class GlbReader {
 public:
  GlbReader(const fs::path& path, const tinygltf::Model& model) : path_(path), m_(model) {}

  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(path_.string() + ": " + what); }

  // The mesh, labels and nodes of the default scene into `out`.
  void gather(GlbContents& out) {
    std::vector<int> roots;
    if (!m_.scenes.empty()) {
      const int s = m_.defaultScene >= 0 ? m_.defaultScene : 0;
      if (static_cast<size_t>(s) >= m_.scenes.size()) fail("default scene " + std::to_string(s) + " does not exist");
      roots = m_.scenes[static_cast<size_t>(s)].nodes;
    } else {
      // No scene: show every node that is nobody's child.
      std::vector<bool> is_child(m_.nodes.size(), false);
      for (const auto& n : m_.nodes) {
        for (int c : n.children) {
          if (c >= 0 && static_cast<size_t>(c) < is_child.size()) is_child[static_cast<size_t>(c)] = true;
        }
      }
      for (size_t i = 0; i < m_.nodes.size(); ++i) {
        if (!is_child[i]) roots.push_back(static_cast<int>(i));
      }
    }
    visited_.assign(m_.nodes.size(), false);
    walk(roots);
    out.mesh = std::move(mesh_);
    if (!all_normals_) out.mesh.normals.clear();
    if (!all_colors_) out.mesh.colors.clear();
    out.labels = std::move(labels_);
    if (!all_labels_) out.labels.ids.clear();
    if (!all_confidences_) out.labels.confidences.clear();
    out.nodes = std::move(nodes_);
  }

 private:
  // Depth first, each node before its children and children in order, as
  // a recursive walk would go, but with a stack of its own: a chain of
  // nodes as deep as the file likes (10,000 overflowed the call stack)
  // costs heap memory, one entry per node waiting its turn.
  void walk(const std::vector<int>& roots) {
    struct Pending {
      int index;
      Eigen::Matrix4d parent;  // the world transform of its parent
    };
    std::vector<Pending> stack;
    for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.push_back({*r, Eigen::Matrix4d::Identity()});
    while (!stack.empty()) {
      const Pending next = std::move(stack.back());
      stack.pop_back();
      const Eigen::Matrix4d world = visit(next.index, next.parent);
      const std::vector<int>& children = m_.nodes[static_cast<size_t>(next.index)].children;
      for (auto c = children.rbegin(); c != children.rend(); ++c) stack.push_back({*c, world});
    }
  }

  // Gathers node `index` (its mesh, if any) under its parent's world
  // transform; returns its own, which its children are gathered under.
  Eigen::Matrix4d visit(int index, const Eigen::Matrix4d& parent) {
    if (index < 0 || static_cast<size_t>(index) >= m_.nodes.size()) fail("node " + std::to_string(index) + " does not exist");
    // glTF node graphs are trees; a node reached twice means a cycle or a
    // shared child, both invalid.
    if (visited_[static_cast<size_t>(index)]) fail("node " + std::to_string(index) + " appears twice in the scene graph");
    visited_[static_cast<size_t>(index)] = true;
    const tinygltf::Node& node = m_.nodes[static_cast<size_t>(index)];
    const Eigen::Matrix4d world = parent * local_transform(node, index);
    if (node.mesh >= 0) {
      if (static_cast<size_t>(node.mesh) >= m_.meshes.size()) fail("node " + std::to_string(index) + " shows mesh " + std::to_string(node.mesh) + ", which does not exist");
      const tinygltf::Mesh& mesh = m_.meshes[static_cast<size_t>(node.mesh)];
      GlbNode shown;
      shown.name = node.name;
      if (!node.extras_json_string.empty()) {
        try {
          shown.extras = nlohmann::json::parse(node.extras_json_string);
        } catch (const nlohmann::json::exception& e) {
          fail("node " + std::to_string(index) + ": extras are not valid JSON: " + e.what());
        }
      }
      shown.first_triangle = mesh_.triangle_count();
      for (size_t p = 0; p < mesh.primitives.size(); ++p) {
        add_primitive(mesh.primitives[p], "mesh " + std::to_string(node.mesh) + " primitive " + std::to_string(p), world);
      }
      shown.triangle_count = mesh_.triangle_count() - shown.first_triangle;
      nodes_.push_back(std::move(shown));
    }
    return world;
  }

  Eigen::Matrix4d local_transform(const tinygltf::Node& n, int index) const {
    const std::string where = "node " + std::to_string(index);
    if (!n.matrix.empty()) {
      if (n.matrix.size() != 16) fail(where + ": matrix needs 16 numbers");
      Eigen::Matrix4d m;
      for (int c = 0; c < 4; ++c) {
        for (int r = 0; r < 4; ++r) m(r, c) = n.matrix[static_cast<size_t>(4 * c + r)];  // column-major
      }
      return m;
    }
    Eigen::Affine3d t = Eigen::Affine3d::Identity();
    if (!n.translation.empty()) {
      if (n.translation.size() != 3) fail(where + ": translation needs 3 numbers");
      t.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
    }
    if (!n.rotation.empty()) {
      if (n.rotation.size() != 4) fail(where + ": rotation needs 4 numbers");
      // glTF stores the quaternion as x, y, z, w.
      t.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized());
    }
    if (!n.scale.empty()) {
      if (n.scale.size() != 3) fail(where + ": scale needs 3 numbers");
      t.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
    }
    return t.matrix();
  }

  Elements elements(int index, const std::string& what) const {
    if (index < 0 || static_cast<size_t>(index) >= m_.accessors.size()) {
      fail(what + ": accessor " + std::to_string(index) + " does not exist");
    }
    const tinygltf::Accessor& a = m_.accessors[static_cast<size_t>(index)];
    if (a.sparse.isSparse) fail(what + ": sparse accessors are not supported");
    if (a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= m_.bufferViews.size()) {
      fail(what + ": accessor " + std::to_string(index) + " has no buffer view");
    }
    const tinygltf::BufferView& view = m_.bufferViews[static_cast<size_t>(a.bufferView)];
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= m_.buffers.size()) {
      fail(what + ": buffer view " + std::to_string(a.bufferView) + " refers to a missing buffer");
    }
    const std::vector<unsigned char>& buffer = m_.buffers[static_cast<size_t>(view.buffer)].data;
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) {
      fail(what + ": buffer view " + std::to_string(a.bufferView) + " runs past the end of its buffer");
    }
    const int component_bytes = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
    const int components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
    const int stride = a.ByteStride(view);
    if (component_bytes <= 0 || components <= 0 || stride <= 0) {
      fail(what + ": accessor " + std::to_string(index) + " has an invalid type, component type or stride");
    }
    const size_t element_bytes = static_cast<size_t>(component_bytes) * static_cast<size_t>(components);
    const size_t length = view.byteLength;
    if (a.count == 0) fail(what + ": accessor " + std::to_string(index) + " is empty");
    // offset + stride * (count - 1) + element <= length, without overflow.
    if (a.byteOffset > length || element_bytes > length - a.byteOffset ||
        (a.count - 1) > (length - a.byteOffset - element_bytes) / static_cast<size_t>(stride)) {
      fail(what + ": accessor " + std::to_string(index) + " (" + std::to_string(a.count) +
           " elements) runs past the end of buffer view " + std::to_string(a.bufferView));
    }
    Elements e;
    e.data = buffer.data() + view.byteOffset + a.byteOffset;
    e.stride = static_cast<size_t>(stride);
    e.count = a.count;
    e.component_type = a.componentType;
    e.components = components;
    e.normalized = a.normalized;
    return e;
  }

  template <typename T>
  static T load(const unsigned char* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
  }

  void add_primitive(const tinygltf::Primitive& p, const std::string& where, const Eigen::Matrix4d& world) {
    if (p.mode != -1 && p.mode != TINYGLTF_MODE_TRIANGLES) {
      fail(where + ": primitive mode " + std::to_string(p.mode) + " is not supported, only triangles (4)");
    }
    const auto position_it = p.attributes.find("POSITION");
    if (position_it == p.attributes.end()) fail(where + ": no POSITION attribute");
    const Elements pos = elements(position_it->second, where + " POSITION");
    if (pos.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT || pos.components != 3) {
      fail(where + ": POSITION must be float VEC3");
    }
    // Vertices another primitive already brought in (same accessors, same
    // transform) are not read again: its triangles index those.
    size_t base = mesh_.vertex_count();
    bool shared = false;
    for (const LoadedVertices& l : loaded_) {
      if (l.attributes == p.attributes && l.world == world) {
        base = l.base;
        shared = true;
        break;
      }
    }
    if (!shared) {
      if (base + pos.count > std::numeric_limits<uint32_t>::max()) fail(where + ": more than 2^32 vertices in all");
      loaded_.push_back({p.attributes, world, base});
      add_vertices(p, where, world, pos, base);
    }
    add_triangles(p, where, world, pos, base);
  }

  void add_vertices(const tinygltf::Primitive& p, const std::string& where, const Eigen::Matrix4d& world,
                    const Elements& pos, size_t base) {
    const bool identity = world == Eigen::Matrix4d::Identity();
    const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
    const Eigen::Matrix3d normal_matrix = linear.inverse().transpose();
    for (size_t i = 0; i < pos.count; ++i) {
      const unsigned char* e = pos.at(i);
      float xyz[3] = {load<float>(e), load<float>(e + 4), load<float>(e + 8)};
      if (!identity) {
        const Eigen::Vector4d q = world * Eigen::Vector4d(xyz[0], xyz[1], xyz[2], 1.0);
        for (int k = 0; k < 3; ++k) xyz[k] = static_cast<float>(q[k]);
      }
      mesh_.positions.insert(mesh_.positions.end(), xyz, xyz + 3);
    }

    const auto normal_it = p.attributes.find("NORMAL");
    if (normal_it == p.attributes.end()) {
      all_normals_ = false;
    } else {
      const Elements n = elements(normal_it->second, where + " NORMAL");
      if (n.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT || n.components != 3) fail(where + ": NORMAL must be float VEC3");
      if (n.count != pos.count) fail(where + ": NORMAL and POSITION differ in count");
      mesh_.normals.resize(3 * base, 0.0f);  // earlier primitives without normals
      for (size_t i = 0; i < n.count; ++i) {
        const unsigned char* e = n.at(i);
        float xyz[3] = {load<float>(e), load<float>(e + 4), load<float>(e + 8)};
        if (!identity) {
          const Eigen::Vector3d q = (normal_matrix * Eigen::Vector3d(xyz[0], xyz[1], xyz[2])).normalized();
          for (int k = 0; k < 3; ++k) xyz[k] = static_cast<float>(q[k]);
        }
        mesh_.normals.insert(mesh_.normals.end(), xyz, xyz + 3);
      }
    }

    const auto color_it = p.attributes.find("COLOR_0");
    if (color_it == p.attributes.end()) {
      all_colors_ = false;
    } else {
      const Elements c = elements(color_it->second, where + " COLOR_0");
      if (c.components != 3 && c.components != 4) fail(where + ": COLOR_0 must be VEC3 or VEC4");
      if (c.count != pos.count) fail(where + ": COLOR_0 and POSITION differ in count");
      mesh_.colors.resize(3 * base, 0);
      for (size_t i = 0; i < c.count; ++i) {
        const unsigned char* e = c.at(i);
        for (int k = 0; k < 3; ++k) {  // alpha, if any, is dropped
          uint8_t v = 0;
          switch (c.component_type) {
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = e[k]; break;
            case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
              v = static_cast<uint8_t>(std::lround(load<uint16_t>(e + 2 * k) / 257.0));  // 65535 / 255
              break;
            case TINYGLTF_COMPONENT_TYPE_FLOAT: {
              const float f = load<float>(e + 4 * k);
              v = static_cast<uint8_t>(std::lround(std::isfinite(f) ? std::clamp(f, 0.0f, 1.0f) * 255.0 : 0.0));
              break;
            }
            default: fail(where + ": COLOR_0 must be float, unsigned byte or unsigned short");
          }
          mesh_.colors.push_back(v);
        }
      }
    }

    add_labels(p, where, pos, base);
  }

  // _LABEL and _CONFIDENCE, the labelled writer's custom attributes.
  void add_labels(const tinygltf::Primitive& p, const std::string& where, const Elements& pos, size_t base) {
    const auto label_it = p.attributes.find("_LABEL");
    if (label_it == p.attributes.end()) {
      all_labels_ = false;
    } else {
      const Elements l = elements(label_it->second, where + " _LABEL");
      if (l.components != 1 || l.normalized ||
          (l.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && l.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)) {
        fail(where + ": _LABEL must be a SCALAR of unsigned byte or unsigned short, not normalized");
      }
      if (l.count != pos.count) fail(where + ": _LABEL and POSITION differ in count");
      labels_.ids.resize(base, 0);
      for (size_t i = 0; i < l.count; ++i) {
        const unsigned char* e = l.at(i);
        labels_.ids.push_back(l.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ? e[0] : load<uint16_t>(e));
      }
    }
    const auto confidence_it = p.attributes.find("_CONFIDENCE");
    if (confidence_it == p.attributes.end()) {
      all_confidences_ = false;
    } else {
      const Elements c = elements(confidence_it->second, where + " _CONFIDENCE");
      if (c.components != 1 || c.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT) fail(where + ": _CONFIDENCE must be a float SCALAR");
      if (c.count != pos.count) fail(where + ": _CONFIDENCE and POSITION differ in count");
      labels_.confidences.resize(base, 0.0f);
      for (size_t i = 0; i < c.count; ++i) labels_.confidences.push_back(load<float>(c.at(i)));
    }
  }

  void add_triangles(const tinygltf::Primitive& p, const std::string& where, const Eigen::Matrix4d& world,
                     const Elements& pos, size_t base) {
    const Eigen::Matrix3d linear = world.topLeftCorner<3, 3>();
    const bool flip = linear.determinant() < 0.0;  // mirrored: keep triangles counter-clockwise
    auto add_triangle = [&](uint64_t a, uint64_t b, uint64_t c) {
      for (uint64_t v : {a, b, c}) {
        if (v >= pos.count) fail(where + ": index " + std::to_string(v) + " past the " + std::to_string(pos.count) + " vertices");
      }
      if (flip) std::swap(b, c);
      for (uint64_t v : {a, b, c}) mesh_.indices.push_back(static_cast<uint32_t>(base + v));
    };
    if (p.indices < 0) {
      if (pos.count % 3 != 0) fail(where + ": without indices, the vertex count must be a multiple of 3");
      for (size_t t = 0; t < pos.count; t += 3) add_triangle(t, t + 1, t + 2);
    } else {
      const Elements idx = elements(p.indices, where + " indices");
      if (idx.components != 1) fail(where + ": indices must be SCALAR");
      if (idx.count % 3 != 0) fail(where + ": " + std::to_string(idx.count) + " indices is not a whole number of triangles");
      auto index_at = [&](size_t i) -> uint64_t {
        const unsigned char* e = idx.at(i);
        switch (idx.component_type) {
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return e[0];
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return load<uint16_t>(e);
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load<uint32_t>(e);
        }
        fail(where + ": indices must be unsigned byte, short or int");
      };
      for (size_t t = 0; t < idx.count; t += 3) add_triangle(index_at(t), index_at(t + 1), index_at(t + 2));
    }
  }

  const fs::path& path_;
  const tinygltf::Model& m_;
  std::vector<bool> visited_;
  // Vertices read so far, by the attributes and transform they came with.
  struct LoadedVertices {
    std::map<std::string, int> attributes;
    Eigen::Matrix4d world;
    size_t base;
  };
  std::vector<LoadedVertices> loaded_;
  engine::TriangleMesh mesh_;
  VertexLabels labels_;
  std::vector<GlbNode> nodes_;
  bool all_normals_ = true, all_colors_ = true, all_labels_ = true, all_confidences_ = true;
};

std::vector<unsigned char> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  const std::streamoff size = in.tellg();
  if (size < 0) throw std::runtime_error(path.string() + ": cannot read");
  std::vector<unsigned char> bytes(static_cast<size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) throw std::runtime_error(path.string() + ": read error");
  return bytes;
}

}  // namespace

GlbContents read_glb(const fs::path& path) {
  const std::vector<unsigned char> bytes = read_bytes(path);
  auto fail = [&](const std::string& what) { throw std::runtime_error(path.string() + ": " + what); };
  // Our own header checks first: tinygltf's messages for these say neither
  // what was expected nor by how much the file falls short.
  if (bytes.size() < 12 || std::memcmp(bytes.data(), "glTF", 4) != 0) fail("not a binary glTF (.glb) file: no glTF header");
  uint32_t version = 0, length = 0;
  std::memcpy(&version, bytes.data() + 4, 4);
  std::memcpy(&length, bytes.data() + 8, 4);
  if (version != 2) fail("glTF binary container version " + std::to_string(version) + ", expected 2");
  if (length > bytes.size()) {
    fail("truncated: the header says " + std::to_string(length) + " bytes, the file has " + std::to_string(bytes.size()));
  }
  if (length < bytes.size()) {
    fail("the header says " + std::to_string(length) + " bytes, the file has " + std::to_string(bytes.size()));
  }

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_image, nullptr);
  loader.SetStoreOriginalJSONForExtrasAndExtensions(true);
  tinygltf::Model model;
  std::string err, warn;
  const std::string base_dir = path.parent_path().string();
  bool loaded = false;
  try {
    loaded = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()),
                                         base_dir);
  } catch (const std::exception& e) {
    // tinygltf 2.7 indexes some arrays with at() on untrusted indices.
    err = e.what();
  }
  if (!loaded) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    fail("invalid glTF: " + (err.empty() ? std::string("tinygltf rejected it") : err));
  }
  for (const std::string& ext : model.extensionsRequired) fail("requires glTF extension " + ext + ", which semfuse does not read");

  GlbContents out;
  out.generator = model.asset.generator;
  if (!model.asset.extras_json_string.empty()) {
    try {
      out.extras = nlohmann::json::parse(model.asset.extras_json_string);
    } catch (const nlohmann::json::exception& e) {
      fail(std::string("asset.extras is not valid JSON: ") + e.what());
    }
  }
  GlbReader(path, model).gather(out);
  return out;
}

}  // namespace semfuse::host
