// glTF export: write_glb -> read_glb round trips bit for bit (positions,
// normals, colours, indices) with the extras; normals are repaired to unit
// length; GltfBuilder takes custom attributes and several nodes; broken,
// truncated and unsupported .glb files give one error naming the file; a
// failed write leaves nothing at the target; primitives sharing vertex
// accessors read back sharing vertices, and nodes come back with their
// names, extras and triangle ranges. The Khronos validator runs on
// real output in the gltf.validator ctest entry (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <span>

#include "host/io/gltf_builder.h"
#include "host/io/gltf_reader.h"
#include "host/io/gltf_writer.h"
#include "host/version.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class GltfExport : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("semfuse-test-gltf-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// A random but valid mesh: awkward float values (negative zero, tiny and
// large magnitudes), unit normals, every colour byte value, and vertices
// shared between triangles.
engine::TriangleMesh random_mesh(size_t vertices, size_t triangles, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-5.0f, 5.0f);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  engine::TriangleMesh m;
  for (size_t v = 0; v < vertices; ++v) {
    for (int k = 0; k < 3; ++k) m.positions.push_back(coord(rng));
    float n[3] = {gauss(rng), gauss(rng), gauss(rng)};
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (float c : n) m.normals.push_back(c / len);
    for (int k = 0; k < 3; ++k) m.colors.push_back(static_cast<uint8_t>((v * 3 + k) % 256));
  }
  m.positions[0] = -0.0f;
  m.positions[1] = 1e-30f;
  m.positions[2] = 3.0e5f;
  std::uniform_int_distribution<uint32_t> pick(0, static_cast<uint32_t>(vertices - 1));
  for (size_t t = 0; t < triangles; ++t) {
    for (int k = 0; k < 3; ++k) m.indices.push_back(pick(rng));
  }
  return m;
}

json sample_parameters() {
  return {{"parameters",
           {{"voxel_size", 0.02f},
            {"trunc_voxels", 4.0f},
            {"gc_every_frames", 32},
            {"frames", "all"},
            {"big", 5000000000LL},
            {"nested", {{"list", {1, 2.5, "x", true}}}}}}};
}

void expect_same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
}

void expect_error(const fs::path& path, const std::string& part) {
  try {
    host::read_glb(path);
    ADD_FAILURE() << "expected an error reading " << path;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

TEST_F(GltfExport, RoundTripIsExact) {
  const engine::TriangleMesh mesh = random_mesh(5000, 9000, 7);
  const fs::path path = dir_ / "mesh.glb";
  host::write_glb(path, mesh, sample_parameters());
  EXPECT_FALSE(fs::exists(dir_ / "mesh.glb.partial"));
  const host::GlbContents back = host::read_glb(path);
  expect_same_bits(back.mesh.positions, mesh.positions);
  expect_same_bits(back.mesh.normals, mesh.normals);
  EXPECT_EQ(back.mesh.colors, mesh.colors);
  EXPECT_EQ(back.mesh.indices, mesh.indices);
  EXPECT_EQ(back.generator, std::string("semfuse ") + host::kVersion);
  EXPECT_EQ(back.extras, sample_parameters());
  EXPECT_EQ(back.extras["parameters"]["voxel_size"].get<float>(), 0.02f);
  EXPECT_EQ(back.extras["parameters"]["big"].get<int64_t>(), 5000000000LL);
}

TEST_F(GltfExport, MeshWithoutColoursOrNormals) {
  engine::TriangleMesh mesh = random_mesh(10, 4, 3);
  mesh.colors.clear();
  mesh.normals.clear();
  host::write_glb(dir_ / "plain.glb", mesh);
  const host::GlbContents back = host::read_glb(dir_ / "plain.glb");
  expect_same_bits(back.mesh.positions, mesh.positions);
  EXPECT_TRUE(back.mesh.normals.empty());
  EXPECT_TRUE(back.mesh.colors.empty());
  EXPECT_EQ(back.mesh.indices, mesh.indices);
  EXPECT_TRUE(back.extras.is_null());
}

TEST_F(GltfExport, EmptyMeshIsAValidFileThatReadsBackEmpty) {
  host::write_glb(dir_ / "empty.glb", {}, {{"note", "nothing fused"}});
  const host::GlbContents back = host::read_glb(dir_ / "empty.glb");
  EXPECT_EQ(back.mesh.vertex_count(), 0u);
  EXPECT_EQ(back.mesh.triangle_count(), 0u);
  EXPECT_EQ(back.extras["note"], "nothing fused");
  // No buffer at all: glTF buffers and accessors may not be empty.
  std::ifstream in(dir_ / "empty.glb", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(bytes.find("\"buffers\""), std::string::npos);
  EXPECT_EQ(bytes.find("BIN"), std::string::npos);
}

TEST_F(GltfExport, NormalsAreRepairedToUnitLength) {
  // Two triangles in the z = 0 plane (face normal +z) and one in the x = 0
  // plane (+x), plus an unused vertex.
  engine::TriangleMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, /*4*/ 0, 0, 1, /*5*/ 0, 1, 1, /*6*/ 5, 5, 5};
  mesh.indices = {0, 1, 2, 1, 3, 2, 0, 2, 5};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  mesh.normals = {0, 0, 0,        // zero, in a +z and the +x triangle
                  0, 0, 1,        // good: kept
                  nan, 0, 0,      // NaN, in two +z triangles and the +x one
                  0, 0, 2,        // length 2, in one +z triangle
                  0.6f, 0.8f, 0,  // good, unused: kept
                  0, 0, 0,        // zero, in the +x triangle only
                  0, 0, 0};       // zero, in no triangle: (0, 0, 1)
  size_t repaired = 0;
  const std::vector<float> n = host::unit_normals(mesh, &repaired);
  EXPECT_EQ(repaired, 5u);
  for (size_t v = 0; v < 7; ++v) {
    const double len = std::sqrt(double(n[3 * v]) * n[3 * v] + double(n[3 * v + 1]) * n[3 * v + 1] +
                                 double(n[3 * v + 2]) * n[3 * v + 2]);
    EXPECT_NEAR(len, 1.0, 1e-6) << "vertex " << v;
  }
  auto normal = [&](size_t v) { return std::vector<float>(n.begin() + 3 * v, n.begin() + 3 * v + 3); };
  EXPECT_NEAR(n[0], std::sqrt(0.5), 1e-7);  // (1, 0, 1) / sqrt 2: both faces have the same area
  EXPECT_EQ(n[1], 0.0f);
  EXPECT_NEAR(n[2], std::sqrt(0.5), 1e-7);
  EXPECT_EQ(normal(1), (std::vector<float>{0, 0, 1}));
  EXPECT_NEAR(n[6], 1 / std::sqrt(5.0), 1e-7);  // (1, 0, 2) / sqrt 5
  EXPECT_NEAR(n[8], 2 / std::sqrt(5.0), 1e-7);
  EXPECT_EQ(normal(3), (std::vector<float>{0, 0, 1}));
  EXPECT_EQ(normal(4), (std::vector<float>{0.6f, 0.8f, 0}));
  EXPECT_EQ(normal(5), (std::vector<float>{1, 0, 0}));
  EXPECT_EQ(normal(6), (std::vector<float>{0, 0, 1}));

  host::write_glb(dir_ / "repaired.glb", mesh);
  EXPECT_EQ(host::read_glb(dir_ / "repaired.glb").mesh.normals, n);
}

TEST_F(GltfExport, BuilderTakesCustomAttributesAndSeveralNodes) {
  // Two primitives in two nodes, as one-node-per-class export will write.
  host::GltfBuilder gltf("semfuse test");
  const engine::TriangleMesh a = random_mesh(6, 2, 1), b = random_mesh(5, 3, 2);
  std::vector<host::GltfBuilder::Primitive> prims;
  for (const engine::TriangleMesh* m : {&a, &b}) {
    host::GltfBuilder::Primitive p;
    p.attributes["POSITION"] = gltf.add_attribute("POSITION", std::span(m->positions), 3, true);
    p.attributes["COLOR_0"] = gltf.add_attribute("COLOR_0", std::span(m->colors), 3, true);
    const std::vector<uint16_t> labels(m->vertex_count(), m == &a ? 5 : 7);
    const std::vector<float> confidence(m->vertex_count(), 0.25f);
    p.attributes["_LABEL"] = gltf.add_attribute("_LABEL", std::span(labels), 1, false);
    p.attributes["_CONFIDENCE"] = gltf.add_attribute("_CONFIDENCE", std::span(confidence), 1, false);
    p.indices = gltf.add_indices(m->indices, m->vertex_count());
    prims.push_back(p);
  }
  EXPECT_EQ(gltf.add_mesh_node("chair", {prims[0]}), 0);
  EXPECT_EQ(gltf.add_mesh_node("table", {prims[1]}), 1);
  gltf.write(dir_ / "classes.glb");

  const host::GlbContents back = host::read_glb(dir_ / "classes.glb");
  EXPECT_EQ(back.generator, "semfuse test");
  ASSERT_EQ(back.mesh.vertex_count(), 11u);
  std::vector<float> positions = a.positions;
  positions.insert(positions.end(), b.positions.begin(), b.positions.end());
  expect_same_bits(back.mesh.positions, positions);
  std::vector<uint32_t> indices = a.indices;
  for (uint32_t i : b.indices) indices.push_back(i + 6);
  EXPECT_EQ(back.mesh.indices, indices);
  EXPECT_TRUE(back.mesh.normals.empty());  // neither primitive has NORMAL
  EXPECT_EQ(back.mesh.colors.size(), 33u);

  // The JSON says what the validator needs: 2-byte labels padded to a 4-byte
  // stride, bounds on POSITION.
  const std::string glb = gltf.glb();
  uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  const json doc = json::parse(glb.substr(20, json_length));
  EXPECT_EQ(doc["meshes"].size(), 2u);
  EXPECT_EQ(doc["scenes"][0]["nodes"], json::array({0, 1}));
  const json& labels = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["_LABEL"].get<int>()];
  EXPECT_EQ(labels["componentType"], 5123);
  EXPECT_EQ(doc["bufferViews"][labels["bufferView"].get<int>()]["byteStride"], 4);
  const json& pos = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()];
  EXPECT_EQ(pos["min"].size(), 3u);
  EXPECT_EQ(pos["max"].size(), 3u);
  for (const json& view : doc["bufferViews"]) EXPECT_EQ(view.value("byteOffset", 0) % 4, 0);
}

TEST_F(GltfExport, ColourAndIndexLayout) {
  // COLOR_0 as normalized unsigned byte VEC3: 3-byte elements must be padded
  // to byteStride 4 to keep every element 4-byte aligned.
  const engine::TriangleMesh mesh = random_mesh(4, 2, 5);
  const fs::path path = dir_ / "c.glb";
  host::write_glb(path, mesh);
  std::ifstream in(path, std::ios::binary);
  const std::string glb((std::istreambuf_iterator<char>(in)), {});
  uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  const json doc = json::parse(glb.substr(20, json_length));
  const json& prim = doc["meshes"][0]["primitives"][0];
  const json& color = doc["accessors"][prim["attributes"]["COLOR_0"].get<int>()];
  EXPECT_EQ(color["componentType"], 5121);
  EXPECT_EQ(color["type"], "VEC3");
  EXPECT_EQ(color["normalized"], true);
  EXPECT_EQ(doc["bufferViews"][color["bufferView"].get<int>()]["byteStride"], 4);
  EXPECT_EQ(doc["accessors"][prim["indices"].get<int>()]["componentType"], 5125);
  EXPECT_EQ(doc["asset"]["generator"], std::string("semfuse ") + host::kVersion);
  EXPECT_EQ(doc["materials"][prim["material"].get<int>()]["pbrMetallicRoughness"]["metallicFactor"], 0.0);
}

// A .glb assembled by hand, to hand the reader what no writer of ours makes.
void write_glb_bytes(const fs::path& path, std::string json_text, const std::string& bin) {
  while (json_text.size() % 4) json_text += ' ';
  std::string out = "glTF";
  auto u32 = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + json_text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  u32(static_cast<uint32_t>(json_text.size()));
  u32(0x4E4F534A);
  out += json_text;
  if (!bin.empty()) {
    u32(static_cast<uint32_t>(bin.size()));
    u32(0x004E4942);
    out += bin;
  }
  std::ofstream(path, std::ios::binary) << out;
}

// One triangle: 3 float positions (36 bytes) and 3 uint32 indices (12).
json one_triangle() {
  return json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "buffers": [{"byteLength": 48}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 12}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5125, "count": 3, "type": "SCALAR"}]})");
}

std::string one_triangle_bin(uint32_t last_index = 2) {
  const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint32_t idx[3] = {0, 1, last_index};
  std::string bin(reinterpret_cast<const char*>(p), sizeof(p));
  bin.append(reinterpret_cast<const char*>(idx), sizeof(idx));
  return bin;
}

TEST_F(GltfExport, PrimitivesSharingAccessorsShareVertices) {
  // Two nodes over one set of vertex accessors with their own triangles (the
  // labelled writer's layout) read back as one set of vertices; a third
  // node showing the same mesh moved elsewhere gets its own copy.
  host::GltfBuilder gltf("semfuse test");
  const engine::TriangleMesh m = random_mesh(8, 6, 3);
  host::GltfBuilder::Primitive shared;
  shared.attributes["POSITION"] = gltf.add_attribute("POSITION", std::span(m.positions), 3, true);
  shared.attributes["NORMAL"] = gltf.add_attribute("NORMAL", std::span(m.normals), 3, false);
  host::GltfBuilder::Primitive first = shared, second = shared;
  first.indices = gltf.add_indices(std::span(m.indices).subspan(0, 6), m.vertex_count());
  second.indices = gltf.add_indices(std::span(m.indices).subspan(6), m.vertex_count());
  EXPECT_EQ(gltf.add_mesh_node("first", {first}, {{"class_id", 3}}), 0);
  EXPECT_EQ(gltf.add_mesh_node("second", {second}), 1);
  EXPECT_THROW(gltf.add_mesh_node("bad", {first}, json::array({1})), std::invalid_argument);
  EXPECT_THROW(gltf.add_mesh_node("bad", {first}, {{"empty", json::object()}}), std::invalid_argument);
  gltf.write(dir_ / "shared.glb");
  const host::GlbContents back = host::read_glb(dir_ / "shared.glb");
  expect_same_bits(back.mesh.positions, m.positions);
  expect_same_bits(back.mesh.normals, m.normals);
  EXPECT_EQ(back.mesh.indices, m.indices);
  ASSERT_EQ(back.nodes.size(), 2u);  // the refused nodes left nothing behind
  EXPECT_EQ(back.nodes[0].name, "first");
  EXPECT_EQ(back.nodes[0].extras, json({{"class_id", 3}}));
  EXPECT_EQ(back.nodes[0].first_triangle, 0u);
  EXPECT_EQ(back.nodes[0].triangle_count, 2u);
  EXPECT_TRUE(back.nodes[1].extras.is_null());
  EXPECT_EQ(back.nodes[1].first_triangle, 2u);
  EXPECT_EQ(back.nodes[1].triangle_count, 4u);
  EXPECT_TRUE(back.labels.ids.empty());
  EXPECT_TRUE(back.labels.confidences.empty());

  // The same mesh under a translation is other vertices.
  std::ifstream in(dir_ / "shared.glb", std::ios::binary);
  const std::string glb((std::istreambuf_iterator<char>(in)), {});
  uint32_t json_length = 0, bin_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  std::memcpy(&bin_length, glb.data() + 20 + json_length, 4);
  json doc = json::parse(glb.substr(20, json_length));
  doc["nodes"].push_back({{"mesh", 0}, {"translation", {1, 0, 0}}});
  doc["scenes"][0]["nodes"].push_back(2);
  write_glb_bytes(dir_ / "moved.glb", doc.dump(), glb.substr(28 + json_length, bin_length));
  const host::GlbContents moved = host::read_glb(dir_ / "moved.glb");
  ASSERT_EQ(moved.mesh.vertex_count(), 16u);
  EXPECT_EQ(moved.mesh.positions[24], m.positions[0] + 1.0f);
  EXPECT_EQ(moved.mesh.indices.size(), m.indices.size() + 6);
  EXPECT_EQ(moved.mesh.indices.back(), m.indices[5] + 8);
  ASSERT_EQ(moved.nodes.size(), 3u);
  EXPECT_EQ(moved.nodes[2].first_triangle, 6u);
}

TEST_F(GltfExport, ReadsHandMadeFilesWithTransforms) {
  const fs::path path = dir_ / "hand.glb";
  write_glb_bytes(path, one_triangle().dump(), one_triangle_bin());
  const host::GlbContents plain = host::read_glb(path);
  EXPECT_EQ(plain.mesh.positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
  EXPECT_EQ(plain.mesh.indices, (std::vector<uint32_t>{0, 1, 2}));

  // A parent translation and a mirroring child scale: positions move, the
  // winding flips so the triangle still faces the same side.
  json doc = one_triangle();
  doc["nodes"] = json::parse(R"([{"translation": [1, 2, 3], "children": [1]}, {"mesh": 0, "scale": [-1, 1, 1]}])");
  write_glb_bytes(path, doc.dump(), one_triangle_bin());
  const host::GlbContents moved = host::read_glb(path);
  EXPECT_EQ(moved.mesh.positions, (std::vector<float>{1, 2, 3, 0, 2, 3, 1, 3, 3}));
  EXPECT_EQ(moved.mesh.indices, (std::vector<uint32_t>{0, 2, 1}));
}

// A scene root with a chain of 100,000 child nodes (issue 21: 10,000 ran the
// recursive walk out of stack, exit 139) reads back, every translation
// applied; and the walk keeps its order, each node before its children,
// children in order, with a mesh on the way down and one at each end.
TEST_F(GltfExport, DeepNodeChainsReadBack) {
  constexpr int kDepth = 100000;
  auto name = [](int i) {
    std::string n = "n";
    return n += std::to_string(i);
  };
  json doc = one_triangle();
  json nodes = json::array();
  for (int i = 0; i < kDepth; ++i) {
    json node = {{"translation", {1, 0, 0}}, {"name", name(i)}};
    if (i + 1 < kDepth) node["children"] = {i + 1};
    if (i == 1 || i + 1 == kDepth) node["mesh"] = 0;
    nodes.push_back(node);
  }
  // A sibling of the chain's head, after it in the scene: gathered last.
  nodes.push_back({{"mesh", 0}, {"name", "sibling"}});
  doc["nodes"] = nodes;
  doc["scenes"][0]["nodes"] = {0, kDepth};
  const fs::path path = dir_ / "deep.glb";
  write_glb_bytes(path, doc.dump(), one_triangle_bin());
  const host::GlbContents deep = host::read_glb(path);
  ASSERT_EQ(deep.nodes.size(), 3u);
  EXPECT_EQ(deep.nodes[0].name, "n1");
  EXPECT_EQ(deep.nodes[1].name, name(kDepth - 1));
  EXPECT_EQ(deep.nodes[2].name, "sibling");
  ASSERT_EQ(deep.mesh.vertex_count(), 9u);
  EXPECT_EQ(std::vector<float>(deep.mesh.positions.begin(), deep.mesh.positions.begin() + 9),
            (std::vector<float>{2, 0, 0, 3, 0, 0, 2, 1, 0}));
  EXPECT_EQ(std::vector<float>(deep.mesh.positions.begin() + 9, deep.mesh.positions.begin() + 18),
            (std::vector<float>{kDepth, 0, 0, kDepth + 1, 0, 0, kDepth, 1, 0}));
  EXPECT_EQ(std::vector<float>(deep.mesh.positions.begin() + 18, deep.mesh.positions.end()),
            (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}));

  // A cycle deep down is still found.
  doc["nodes"][kDepth - 1]["children"] = {5};
  write_glb_bytes(path, doc.dump(), one_triangle_bin());
  expect_error(path, "node 5 appears twice");
}

TEST_F(GltfExport, BadFilesNameTheFile) {
  expect_error(dir_ / "missing.glb", "cannot open");

  std::ofstream(dir_ / "text.glb") << "this is not a glb file at all";
  expect_error(dir_ / "text.glb", "not a binary glTF");

  const fs::path good = dir_ / "good.glb";
  host::write_glb(good, random_mesh(100, 150, 9));
  const auto size = fs::file_size(good);
  fs::copy_file(good, dir_ / "cut.glb");
  fs::resize_file(dir_ / "cut.glb", size / 2);
  expect_error(dir_ / "cut.glb", "truncated");
  fs::copy_file(good, dir_ / "header-only.glb");
  fs::resize_file(dir_ / "header-only.glb", 8);
  expect_error(dir_ / "header-only.glb", "not a binary glTF");

  // The JSON chunk overwritten with junk of the same length.
  {
    std::fstream f(dir_ / "good.glb", std::ios::binary | std::ios::in | std::ios::out);
    f.seekp(20);
    f << "{\"asset\": [[[";
  }
  expect_error(dir_ / "good.glb", "invalid glTF");

  const fs::path path = dir_ / "hand.glb";
  write_glb_bytes(path, one_triangle().dump(), one_triangle_bin(3));
  expect_error(path, "index 3 past the 3 vertices");

  json doc = one_triangle();
  doc["accessors"][0]["count"] = 4;
  write_glb_bytes(path, doc.dump(), one_triangle_bin());
  expect_error(path, "runs past the end of buffer view 0");

  doc = one_triangle();
  doc["meshes"][0]["primitives"][0]["mode"] = 1;
  write_glb_bytes(path, doc.dump(), one_triangle_bin());
  expect_error(path, "mode 1 is not supported");

  doc = one_triangle();
  doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  write_glb_bytes(path, doc.dump(), one_triangle_bin());
  expect_error(path, "KHR_draco_mesh_compression");

  doc = one_triangle();
  doc["nodes"] = json::parse(R"([{"mesh": 0, "children": [0]}])");
  write_glb_bytes(path, doc.dump(), one_triangle_bin());
  expect_error(path, "appears twice");
}

TEST_F(GltfExport, FailedWriteLeavesNoFile) {
  engine::TriangleMesh bad = random_mesh(10, 5, 4);
  bad.indices.back() = 10;  // one past the last vertex
  const fs::path path = dir_ / "bad.glb";
  try {
    host::write_glb(path, bad);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("vertex 10"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(dir_ / "bad.glb.partial"));

  engine::TriangleMesh inf = random_mesh(10, 5, 4);
  inf.positions[4] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(host::write_glb(path, inf), std::runtime_error);
  EXPECT_THROW(host::write_glb(path, random_mesh(10, 5, 4), {{"dropped", nullptr}}), std::runtime_error);
  EXPECT_THROW(host::write_glb(path, random_mesh(10, 5, 4), json::array({1})), std::runtime_error);
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(dir_ / "bad.glb.partial"));

  // A file already there stays whole until a new one is complete.
  host::write_glb(path, random_mesh(10, 5, 4));
  const auto before = fs::file_size(path);
  EXPECT_THROW(host::write_glb(path, bad), std::runtime_error);
  EXPECT_EQ(fs::file_size(path), before);
  EXPECT_EQ(host::read_glb(path).mesh.vertex_count(), 10u);

  EXPECT_THROW(host::write_glb(dir_ / "no-such-dir" / "x.glb", random_mesh(10, 5, 4)), std::runtime_error);
}

}  // namespace
}  // namespace semfuse::test
