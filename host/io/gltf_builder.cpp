#include "host/io/gltf_builder.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "host/runtime/atomic_file.h"

namespace semfuse::host {

struct GltfBuilder::Model {
  tinygltf::Model gltf;
};

namespace {

constexpr size_t kAlign = 4;

size_t round_up(size_t n, size_t to) { return (n + to - 1) / to * to; }

int type_of_components(int components) {
  switch (components) {
    case 1: return TINYGLTF_TYPE_SCALAR;
    case 2: return TINYGLTF_TYPE_VEC2;
    case 3: return TINYGLTF_TYPE_VEC3;
    case 4: return TINYGLTF_TYPE_VEC4;
  }
  throw std::invalid_argument("glTF accessor with " + std::to_string(components) + " components (1 to 4 allowed)");
}

// tinygltf's Value writer silently drops null members and turns empty arrays
// and objects into null, and holds integers as int: refuse what would not
// read back as written, keep integers past int range as (exact) doubles.
tinygltf::Value to_value(const nlohmann::json& j, const std::string& where) {
  using json = nlohmann::json;
  switch (j.type()) {
    case json::value_t::object: {
      if (j.empty()) throw std::invalid_argument("glTF extras: empty object at " + where);
      tinygltf::Value::Object o;
      for (const auto& [key, value] : j.items()) o.emplace(key, to_value(value, where + "/" + key));
      return tinygltf::Value(std::move(o));
    }
    case json::value_t::array: {
      if (j.empty()) throw std::invalid_argument("glTF extras: empty array at " + where);
      tinygltf::Value::Array a;
      for (size_t i = 0; i < j.size(); ++i) a.push_back(to_value(j[i], where + "/" + std::to_string(i)));
      return tinygltf::Value(std::move(a));
    }
    case json::value_t::string: return tinygltf::Value(j.get<std::string>());
    case json::value_t::boolean: return tinygltf::Value(j.get<bool>());
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: {
      constexpr double kExact = 9007199254740992.0;  // 2^53: doubles hold every integer below
      const double d = j.get<double>();
      if (d >= std::numeric_limits<int>::min() && d <= std::numeric_limits<int>::max()) {
        return tinygltf::Value(static_cast<int>(j.get<int64_t>()));
      }
      if (std::fabs(d) > kExact) throw std::invalid_argument("glTF extras: integer beyond 2^53 at " + where);
      return tinygltf::Value(d);
    }
    case json::value_t::number_float: {
      const double d = j.get<double>();
      if (!std::isfinite(d)) throw std::invalid_argument("glTF extras: non-finite number at " + where);
      return tinygltf::Value(d);
    }
    default: throw std::invalid_argument("glTF extras: null or binary value at " + where + " cannot be stored");
  }
}

}  // namespace

GltfBuilder::GltfBuilder(const std::string& generator) : model_(std::make_unique<Model>()) {
  tinygltf::Model& m = model_->gltf;
  m.asset.version = "2.0";
  m.asset.generator = generator;
  // A scene needs some member to serialise as an object even with no nodes
  // (an empty mesh): the name.
  tinygltf::Scene scene;
  scene.name = "semfuse";
  m.scenes.push_back(scene);
  m.defaultScene = 0;
}

GltfBuilder::~GltfBuilder() = default;

int GltfBuilder::add_accessor(const std::string& what, const void* data, size_t element_count,
                              size_t component_bytes, int components, int component_type, bool normalized,
                              int target) {
  if (element_count == 0) throw std::invalid_argument("glTF accessor " + what + ": no elements (glTF needs count >= 1)");
  tinygltf::Model& m = model_->gltf;
  if (m.buffers.empty()) m.buffers.emplace_back();
  std::vector<unsigned char>& bytes = m.buffers[0].data;

  const size_t element_bytes = component_bytes * static_cast<size_t>(components);
  // Vertex attribute elements start on 4-byte boundaries (glTF 2.0, 3.6.2.4);
  // indices are tightly packed and may not have a stride at all.
  const size_t stride = target == TINYGLTF_TARGET_ARRAY_BUFFER ? round_up(element_bytes, kAlign) : element_bytes;
  const size_t offset = round_up(bytes.size(), kAlign);
  const size_t length = stride * element_count;
  if (offset + length > std::numeric_limits<uint32_t>::max() - (1u << 20)) {
    throw std::invalid_argument("glTF accessor " + what + ": the binary buffer would pass 4 GiB, the .glb limit");
  }
  bytes.resize(offset + length, 0);
  const auto* src = static_cast<const unsigned char*>(data);
  if (stride == element_bytes) {
    std::memcpy(bytes.data() + offset, src, length);
  } else {
    for (size_t i = 0; i < element_count; ++i) {
      std::memcpy(bytes.data() + offset + i * stride, src + i * element_bytes, element_bytes);
    }
  }

  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = length;
  view.byteStride = stride == element_bytes ? 0 : stride;  // 0: tightly packed, not written
  view.target = target;
  m.bufferViews.push_back(view);

  tinygltf::Accessor accessor;
  accessor.bufferView = static_cast<int>(m.bufferViews.size() - 1);
  accessor.byteOffset = 0;
  accessor.componentType = component_type;
  accessor.normalized = normalized;
  accessor.count = element_count;
  accessor.type = type_of_components(components);
  m.accessors.push_back(accessor);
  return static_cast<int>(m.accessors.size() - 1);
}

int GltfBuilder::add_attribute(const std::string& what, std::span<const float> values, int components,
                               bool with_bounds) {
  type_of_components(components);
  const size_t n = static_cast<size_t>(components);
  if (values.size() % n != 0) {
    throw std::invalid_argument("glTF accessor " + what + ": " + std::to_string(values.size()) +
                                " values is not a whole number of " + std::to_string(n) + "-component elements");
  }
  // The validator rejects NaN and infinity in any float accessor.
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw std::invalid_argument("glTF accessor " + what + ": element " + std::to_string(i / n) +
                                  " is not finite");
    }
  }
  const int index = add_accessor(what, values.data(), values.size() / n, sizeof(float), components,
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  if (with_bounds) {
    // Bounds are the exact float extremes: the validator compares them with
    // the data and flags any difference.
    std::vector<float> lo(values.begin(), values.begin() + components), hi = lo;
    for (size_t i = 0; i < values.size(); ++i) {
      lo[i % n] = std::min(lo[i % n], values[i]);
      hi[i % n] = std::max(hi[i % n], values[i]);
    }
    tinygltf::Accessor& a = model_->gltf.accessors[static_cast<size_t>(index)];
    a.minValues.assign(lo.begin(), lo.end());
    a.maxValues.assign(hi.begin(), hi.end());
  }
  return index;
}

int GltfBuilder::add_attribute(const std::string& what, std::span<const uint8_t> values, int components,
                               bool normalized) {
  type_of_components(components);
  if (values.size() % static_cast<size_t>(components) != 0) {
    throw std::invalid_argument("glTF accessor " + what + ": values are not a whole number of elements");
  }
  return add_accessor(what, values.data(), values.size() / static_cast<size_t>(components), 1, components,
                      TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, normalized, TINYGLTF_TARGET_ARRAY_BUFFER);
}

int GltfBuilder::add_attribute(const std::string& what, std::span<const uint16_t> values, int components,
                               bool normalized) {
  type_of_components(components);
  if (values.size() % static_cast<size_t>(components) != 0) {
    throw std::invalid_argument("glTF accessor " + what + ": values are not a whole number of elements");
  }
  return add_accessor(what, values.data(), values.size() / static_cast<size_t>(components), 2, components,
                      TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, normalized, TINYGLTF_TARGET_ARRAY_BUFFER);
}

int GltfBuilder::add_indices(std::span<const uint32_t> indices, size_t vertex_count) {
  if (indices.size() % 3 != 0) throw std::invalid_argument("glTF indices: not a whole number of triangles");
  for (size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] >= vertex_count) {
      throw std::invalid_argument("glTF indices: triangle " + std::to_string(i / 3) + " refers to vertex " +
                                  std::to_string(indices[i]) + " of " + std::to_string(vertex_count));
    }
  }
  return add_accessor("indices", indices.data(), indices.size(), sizeof(uint32_t), 1,
                      TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, false, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
}

int GltfBuilder::add_vertex_color_material(const std::string& name) {
  tinygltf::Material material;
  material.name = name;
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 1.0;
  model_->gltf.materials.push_back(material);
  return static_cast<int>(model_->gltf.materials.size() - 1);
}

int GltfBuilder::add_mesh_node(const std::string& name, const std::vector<Primitive>& primitives,
                               const nlohmann::json& extras) {
  tinygltf::Model& m = model_->gltf;
  if (primitives.empty()) throw std::invalid_argument("glTF mesh " + name + ": no primitives");
  if (!extras.is_null() && !extras.is_object()) throw std::invalid_argument("glTF node " + name + ": extras must be a JSON object");
  // Converted first: a refused value must leave the builder as it was.
  const tinygltf::Value node_extras = extras.is_null() ? tinygltf::Value() : to_value(extras, "node " + name);
  tinygltf::Mesh mesh;
  mesh.name = name;
  for (const Primitive& p : primitives) {
    if (!p.attributes.count("POSITION")) throw std::invalid_argument("glTF mesh " + name + ": a primitive without POSITION");
    size_t count = 0;
    for (const auto& [semantic, accessor] : p.attributes) {
      if (accessor < 0 || static_cast<size_t>(accessor) >= m.accessors.size()) {
        throw std::invalid_argument("glTF mesh " + name + ": attribute " + semantic + " names no accessor");
      }
      // Every attribute of one primitive has one element per vertex.
      const size_t c = m.accessors[static_cast<size_t>(accessor)].count;
      if (count != 0 && c != count) {
        throw std::invalid_argument("glTF mesh " + name + ": attribute " + semantic + " has " + std::to_string(c) +
                                    " elements, others " + std::to_string(count));
      }
      count = c;
    }
    if (p.indices >= static_cast<int>(m.accessors.size())) throw std::invalid_argument("glTF mesh " + name + ": bad indices accessor");
    if (p.material >= static_cast<int>(m.materials.size())) throw std::invalid_argument("glTF mesh " + name + ": bad material");
    tinygltf::Primitive primitive;
    primitive.attributes = p.attributes;
    primitive.indices = p.indices;
    primitive.material = p.material;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    mesh.primitives.push_back(primitive);
  }
  m.meshes.push_back(mesh);
  tinygltf::Node node;
  node.name = name;
  node.mesh = static_cast<int>(m.meshes.size() - 1);
  node.extras = node_extras;
  m.nodes.push_back(node);
  const int index = static_cast<int>(m.nodes.size() - 1);
  m.scenes[0].nodes.push_back(index);
  return index;
}

void GltfBuilder::set_asset_extras(const nlohmann::json& extras) {
  if (extras.is_null()) {
    model_->gltf.asset.extras = tinygltf::Value();
    return;
  }
  if (!extras.is_object()) throw std::invalid_argument("glTF asset extras must be a JSON object");
  model_->gltf.asset.extras = to_value(extras, "");
}

void GltfBuilder::serialise(std::ostream& out) const {
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model_->gltf, out, false, true)) {
    throw std::runtime_error("tinygltf could not serialise the glTF asset");
  }
}

std::string GltfBuilder::glb() const {
  std::ostringstream out;
  serialise(out);
  return std::move(out).str();
}

void GltfBuilder::write(const std::filesystem::path& path) const {
  // Straight into the partial file: a scan-sized mesh need not sit in memory
  // twice more as one string. commit() reports any write error.
  AtomicFile file(path);
  serialise(file.stream());
  file.commit();
}

}  // namespace semfuse::host
