// semfuse_gltf_samples DIR: writes .glb files covering what the glTF writer
// can emit besides a reconstructed mesh (that one comes from `semfuse
// reconstruct` in the same ctest fixture), for the Khronos validator to
// check (gltf.validator in tests/CMakeLists.txt):
//   empty.glb     a mesh with no triangles: a scene without nodes
//   repaired.glb  zero, NaN and non-unit normals, repaired on write
//   classes.glb   two nodes (one per class, as labelled export will write),
//                 custom _LABEL (unsigned short) and _CONFIDENCE (float)
//                 attributes, one without normals
//   non-unit-normals.glb  normals of length 2 straight through GltfBuilder
//                 (no repair): the validator must report ACCESSOR_VECTOR3_NON_UNIT,
//                 which shows the check can fail
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <span>
#include <vector>

#include "host/io/gltf_builder.h"
#include "host/io/gltf_writer.h"
#include "host/version.h"

namespace fs = std::filesystem;
using namespace semfuse;

namespace {

// A w x h grid in the z = 0 plane, normals +z, colours by position.
engine::TriangleMesh grid(int w, int h, float x0) {
  engine::TriangleMesh m;
  for (int y = 0; y <= h; ++y) {
    for (int x = 0; x <= w; ++x) {
      m.positions.insert(m.positions.end(), {x0 + 0.1f * x, 0.1f * y, 0.0f});
      m.normals.insert(m.normals.end(), {0.0f, 0.0f, 1.0f});
      m.colors.insert(m.colors.end(), {static_cast<uint8_t>(40 * x), static_cast<uint8_t>(40 * y), 128});
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint32_t a = static_cast<uint32_t>(y * (w + 1) + x), b = a + 1, c = a + static_cast<uint32_t>(w) + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: semfuse_gltf_samples DIR\n");
    return 2;
  }
  try {
    const fs::path dir = argv[1];
    fs::create_directories(dir);
    const nlohmann::json extras = {{"parameters", {{"voxel_size", 0.02f}, {"frames", "all"}}}};

    host::write_glb(dir / "empty.glb", {}, extras);

    engine::TriangleMesh repaired = grid(3, 2, 0.0f);
    repaired.normals[0] = 0.0f;
    repaired.normals[2] = 0.0f;                                           // zero
    repaired.normals[3] = std::numeric_limits<float>::quiet_NaN();        // NaN
    repaired.normals[8] = 3.0f;                                           // length 3
    host::write_glb(dir / "repaired.glb", repaired, extras);

    host::GltfBuilder gltf(std::string("semfuse ") + host::kVersion);
    gltf.set_asset_extras(extras);
    const int material = gltf.add_vertex_color_material("vertex colour");
    int label = 3;
    for (const float x0 : {0.0f, 1.0f}) {
      const engine::TriangleMesh m = grid(2, 2, x0);
      host::GltfBuilder::Primitive p;
      p.attributes["POSITION"] = gltf.add_attribute("POSITION", std::span(m.positions), 3, true);
      if (x0 == 0.0f) p.attributes["NORMAL"] = gltf.add_attribute("NORMAL", std::span(m.normals), 3, false);
      p.attributes["COLOR_0"] = gltf.add_attribute("COLOR_0", std::span(m.colors), 3, true);
      const std::vector<uint16_t> labels(m.vertex_count(), static_cast<uint16_t>(label));
      const std::vector<float> confidence(m.vertex_count(), 0.75f);
      p.attributes["_LABEL"] = gltf.add_attribute("_LABEL", std::span(labels), 1, false);
      p.attributes["_CONFIDENCE"] = gltf.add_attribute("_CONFIDENCE", std::span(confidence), 1, false);
      p.indices = gltf.add_indices(m.indices, m.vertex_count());
      p.material = material;
      gltf.add_mesh_node(label == 3 ? "cabinet" : "chair", {p});
      label = 5;
    }
    gltf.write(dir / "classes.glb");

    host::GltfBuilder broken(std::string("semfuse ") + host::kVersion);
    engine::TriangleMesh m = grid(1, 1, 0.0f);
    for (float& n : m.normals) n *= 2.0f;
    host::GltfBuilder::Primitive p;
    p.attributes["POSITION"] = broken.add_attribute("POSITION", std::span(m.positions), 3, true);
    p.attributes["NORMAL"] = broken.add_attribute("NORMAL", std::span(m.normals), 3, false);
    p.indices = broken.add_indices(m.indices, m.vertex_count());
    broken.add_mesh_node("mesh", {p});
    broken.write(dir / "non-unit-normals.glb");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse_gltf_samples: %s\n", e.what());
    return 1;
  }
  return 0;
}
