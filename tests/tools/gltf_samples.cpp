// semfuse_gltf_samples DIR: writes .glb files covering what the glTF writer
// can emit besides a reconstructed mesh (that one comes from `semfuse
// reconstruct` in the same ctest fixture), for the Khronos validator to
// check (gltf.validator in tests/CMakeLists.txt):
//   empty.glb     a mesh with no triangles: a scene without nodes
//   repaired.glb  zero, NaN and non-unit normals, repaired on write
//   classes.glb   two nodes (one per class, built by hand with GltfBuilder),
//                 custom _LABEL (unsigned short) and _CONFIDENCE (float)
//                 attributes, one without normals
//   non-unit-normals.glb  normals of length 2 straight through GltfBuilder
//                 (no repair): the validator must report ACCESSOR_VECTOR3_NON_UNIT,
//                 which shows the check can fail
//   labelled/     write_labelled_outputs with --export-probs on a labelled
//                 grid (four ScanNet-20 classes in bands, an unobserved
//                 corner): mesh.ply, mesh.glb (one node per class), and
//                 mesh.probs.npy + mesh.probs.json, float32
//   labelled-f16/ the same with float16 probabilities
//   labelled-rgb.glb    the labelled grid coloured by camera colour
//   labelled-empty.glb  a labelled mesh without triangles: the class table alone
// The labelled samples are also what the probs.numpy check loads.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <span>
#include <vector>

#include "host/io/gltf_builder.h"
#include "host/io/gltf_labelled_writer.h"
#include "host/io/gltf_writer.h"
#include "host/io/labelled_outputs.h"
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

// The grid with fused confidences over the ScanNet-20 classes: vertices in
// four bands along x peak at wall, floor, chair and table; the corner near
// the origin was never observed (all zero). The values are no round binary
// fractions, so float16 rounds most of them (probs.numpy compares that
// rounding with numpy's).
engine::TriangleMesh labelled_grid(const host::ClassSet& classes) {
  engine::TriangleMesh m = grid(8, 5, 0.0f);
  m.class_count = static_cast<uint32_t>(classes.size());
  const size_t peaks[4] = {0, 1, 4, 6};  // wall, floor, chair, table in scannet20 order
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    const size_t x = v % 9, y = v / 9;
    std::vector<float> c(classes.size(), 0.0f);
    if (x + y > 1) {
      for (size_t k = 0; k < c.size(); ++k) c[k] = static_cast<float>((v * 37 + k * 11) % 101) / 1010.0f;
      c[peaks[std::min<size_t>(x / 2, 3)]] = static_cast<float>(500 + (v * 13) % 101) / 1010.0f;
    }
    m.class_confidences.insert(m.class_confidences.end(), c.begin(), c.end());
    m.reliability.push_back(1.0f);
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

    const host::ClassSet classes = host::ClassSet::scannet20();
    const engine::TriangleMesh labelled = labelled_grid(classes);
    host::LabelledOutputOptions options;
    options.export_probs = true;
    host::write_labelled_outputs(dir / "labelled", labelled, classes, options, extras);
    options.probs_type = host::NpyFloat::float16;
    host::write_labelled_outputs(dir / "labelled-f16", labelled, classes, options, extras);
    host::write_labelled_glb(dir / "labelled-rgb.glb", labelled, classes, host::ColorMode::rgb, extras);
    engine::TriangleMesh no_triangles = labelled;
    no_triangles.indices.clear();
    host::write_labelled_glb(dir / "labelled-empty.glb", no_triangles, classes, host::ColorMode::classes, extras);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse_gltf_samples: %s\n", e.what());
    return 1;
  }
  return 0;
}
