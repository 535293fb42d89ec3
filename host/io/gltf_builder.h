#pragma once
// GltfBuilder assembles a glTF 2.0 asset in memory and writes it as one
// binary .glb: one buffer holding every accessor's data, a buffer view per
// accessor, meshes of primitives, one node per mesh in a single scene, and
// JSON extras on the asset. It owns the layout rules the Khronos validator
// checks (4-byte alignment of every vertex attribute element, bounds on
// POSITION, buffer-view targets), so exporters only say what goes in: the
// plain mesh writer (gltf_writer.h), and the labelled one
// (gltf_labelled_writer.h) with custom attributes (names starting with an
// underscore: _LABEL, _CONFIDENCE) and one node per class. Primitives may
// share vertex accessors: the labelled writer stores the vertices once and
// gives each class node its own triangles. tinygltf does the serialisation;
// it stays out of this header.

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

namespace semfuse::host {

class GltfBuilder {
 public:
  // One draw call: attribute semantic (POSITION, NORMAL, COLOR_0, _LABEL,
  // ...) -> accessor index, optional indices accessor and material.
  struct Primitive {
    std::map<std::string, int> attributes;
    int indices = -1;
    int material = -1;
  };

  // generator lands in asset.generator, e.g. "semfuse 0.1.0".
  explicit GltfBuilder(const std::string& generator);
  ~GltfBuilder();
  GltfBuilder(const GltfBuilder&) = delete;
  GltfBuilder& operator=(const GltfBuilder&) = delete;

  // Vertex attributes: values.size() / components elements (components 1..4:
  // SCALAR, VEC2, VEC3, VEC4), tightly packed in `values`. Each call appends
  // its own buffer view; elements whose size is not a multiple of 4 bytes are
  // padded to a 4-byte byteStride, as glTF requires of vertex attributes.
  // Float data must be finite (throws std::invalid_argument naming `what`
  // otherwise); with_bounds writes accessor min/max (required on POSITION).
  // Returns the accessor index.
  int add_attribute(const std::string& what, std::span<const float> values, int components, bool with_bounds);
  // Integer attributes; normalized maps 0..max to 0..1 (COLOR_0 needs it).
  int add_attribute(const std::string& what, std::span<const uint8_t> values, int components, bool normalized);
  int add_attribute(const std::string& what, std::span<const uint16_t> values, int components, bool normalized);
  // Triangle indices as UNSIGNED_INT; each must be below vertex_count.
  int add_indices(std::span<const uint32_t> indices, size_t vertex_count);

  // A matte material (no metal, full roughness) whose base colour is
  // multiplied by COLOR_0: glTF's default material is fully metallic, which
  // renders scan colours nearly black in most viewers. Returns its index.
  int add_vertex_color_material(const std::string& name);

  // A mesh of these primitives (triangles) and a node in the scene showing
  // it, with optional application data on the node (a JSON object, same
  // rules as set_asset_extras). Returns the node index.
  int add_mesh_node(const std::string& name, const std::vector<Primitive>& primitives,
                    const nlohmann::json& extras = nullptr);

  // Application data on the asset ("extras"); must be a JSON object. null,
  // empty arrays and empty objects inside it are refused: tinygltf would drop
  // or rewrite them, and what is written must read back the same.
  void set_asset_extras(const nlohmann::json& extras);

  // The whole asset as .glb bytes.
  std::string glb() const;
  // glb() written to a temporary name and renamed into place.
  void write(const std::filesystem::path& path) const;

 private:
  int add_accessor(const std::string& what, const void* data, size_t element_count, size_t component_bytes,
                   int components, int component_type, bool normalized, int target);
  void serialise(std::ostream& out) const;

  struct Model;
  std::unique_ptr<Model> model_;
};

}  // namespace semfuse::host
