#include "host/io/gltf_labelled_writer.h"

#include <span>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "host/io/gltf_builder.h"
#include "host/io/gltf_writer.h"
#include "host/io/mesh_arrays.h"
#include "host/version.h"

namespace semfuse::host {
namespace {

using nlohmann::json;

// One row of the class table: a class of the set, or the "no class" group.
struct ClassGroup {
  uint16_t id = 0;
  std::string name;
  std::array<uint8_t, 3> color{};
  size_t vertices = 0;
  std::vector<uint32_t> indices;  // this group's triangles, in mesh order
  int node = -1;
};

json table_row(const ClassGroup& g) {
  json row = {{"id", g.id},
              {"name", g.name},
              {"color", {g.color[0], g.color[1], g.color[2]}},
              {"vertices", g.vertices},
              {"triangles", g.indices.size() / 3}};
  if (g.node >= 0) row["node"] = g.node;  // tinygltf cannot store null: absent means no node
  return row;
}

}  // namespace

void write_labelled_glb(const std::filesystem::path& path, const engine::TriangleMesh& mesh, const ClassSet& classes,
                        ColorMode colors, const nlohmann::json& extras) {
  auto fail = [&](const std::string& what) { throw std::runtime_error(path.string() + ": cannot write glTF: " + what); };
  if (!extras.is_null() && !extras.is_object()) fail("extras must be a JSON object");
  if (extras.is_object() && extras.contains("classes")) fail("extras already hold a \"classes\" member, which the class table takes");
  try {
    check_mesh_arrays(mesh);
    const VertexLabels labels = label_vertices(mesh, classes);
    const std::vector<uint16_t> triangle_class = triangle_labels(mesh, labels.ids);

    // Groups in set order, "no class" last; ids map to their group.
    std::vector<ClassGroup> groups;
    std::unordered_map<uint16_t, size_t> group_of;
    for (const ClassInfo& c : classes.classes()) {
      group_of.emplace(c.id, groups.size());
      groups.push_back({c.id, c.name, c.color, 0, {}, -1});
    }
    group_of.emplace(kNoClassLabel, groups.size());
    groups.push_back({kNoClassLabel, kNoClassName, kNoClassColor, 0, {}, -1});
    for (uint16_t id : labels.ids) ++groups[group_of.at(id)].vertices;
    for (size_t t = 0; t < triangle_class.size(); ++t) {
      std::vector<uint32_t>& out = groups[group_of.at(triangle_class[t])].indices;
      out.insert(out.end(), mesh.indices.begin() + 3 * t, mesh.indices.begin() + 3 * t + 3);
    }

    GltfBuilder gltf(std::string("semfuse ") + kVersion);
    if (mesh.triangle_count() > 0) {
      // The vertex attributes once, shared by every class's primitive.
      GltfBuilder::Primitive shared;
      shared.attributes["POSITION"] = gltf.add_attribute("POSITION", std::span(mesh.positions), 3, true);
      if (!mesh.normals.empty()) {
        const std::vector<float> normals = unit_normals(mesh);
        shared.attributes["NORMAL"] = gltf.add_attribute("NORMAL", std::span(normals), 3, false);
      }
      if (colors == ColorMode::classes) {
        const std::vector<uint8_t> palette = palette_colors(labels.ids, classes);
        shared.attributes["COLOR_0"] = gltf.add_attribute("COLOR_0", std::span(palette), 3, true);
      } else if (!mesh.colors.empty()) {
        shared.attributes["COLOR_0"] = gltf.add_attribute("COLOR_0", std::span(mesh.colors), 3, true);
      }
      shared.attributes["_LABEL"] = gltf.add_attribute("_LABEL", std::span(labels.ids), 1, false);
      shared.attributes["_CONFIDENCE"] = gltf.add_attribute("_CONFIDENCE", std::span(labels.confidences), 1, false);
      shared.material = gltf.add_vertex_color_material("vertex colour");
      for (ClassGroup& g : groups) {
        if (g.indices.empty()) continue;
        GltfBuilder::Primitive p = shared;
        p.indices = gltf.add_indices(g.indices, mesh.vertex_count());
        g.node = gltf.add_mesh_node(g.name, {p}, {{"class_id", g.id}, {"class_name", g.name}});
      }
    }

    json table = json::array();
    for (size_t i = 0; i + 1 < groups.size(); ++i) table.push_back(table_row(groups[i]));
    json all = extras.is_null() ? json::object() : extras;
    all["classes"] = {{"set", classes.name()},
                      {"color_mode", color_mode_name(colors)},
                      {"triangle_class", "the label most of its vertices have, else its first vertex's"},
                      {"table", table},
                      {"unlabelled", table_row(groups.back())}};
    gltf.set_asset_extras(all);
    gltf.write(path);
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
}

}  // namespace semfuse::host
