// Labelled mesh export: argmax labels and the triangle rule; the labelled
// PLY (ScanNet's `ushort label` plus confidence) and .glb (_LABEL,
// _CONFIDENCE, one node per class, class table in extras) read back exactly;
// palette and camera colours; the .npy writer's header and float16 rounding
// (every half value and every midpoint); write_labelled_outputs as one
// atomic set, and plain meshes written byte for byte as before. numpy and the
// Khronos validator check the same files in the probs.numpy and
// gltf.validator ctest entries (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <span>

#include "host/crf/crf_setup.h"
#include "host/io/gltf_builder.h"
#include "host/io/gltf_labelled_writer.h"
#include "host/io/gltf_reader.h"
#include "host/io/gltf_writer.h"
#include "host/io/labelled_outputs.h"
#include "host/io/npy_writer.h"
#include "host/io/ply_mesh_reader.h"
#include "host/io/ply_writer.h"
#include "host/io/vertex_labels.h"
#include "host/scan/ply_reader.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_annotations.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using host::ClassSet;
using nlohmann::json;

class LabelledExport : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("semfuse-test-labelled-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

json glb_json(const fs::path& path) {
  const std::string glb = read_bytes(path);
  uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  return json::parse(glb.substr(20, json_length));
}

void expect_same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
}

// A mesh over every class of `classes`, as fusion leaves it: random
// distributions (a peaked class per vertex, the rest spread), every tenth
// vertex never observed (all zero), a few exact ties, unit normals, camera
// colours, shared vertices.
engine::TriangleMesh labelled_mesh(size_t vertices, size_t triangles, const ClassSet& classes, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-3.0f, 3.0f), unit(0.0f, 1.0f);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  std::uniform_int_distribution<size_t> pick_class(0, classes.size() - 1);
  engine::TriangleMesh m;
  m.class_count = static_cast<uint32_t>(classes.size());
  for (size_t v = 0; v < vertices; ++v) {
    for (int k = 0; k < 3; ++k) m.positions.push_back(coord(rng));
    float n[3] = {gauss(rng), gauss(rng), gauss(rng)};
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (float c : n) m.normals.push_back(c / len);
    for (int k = 0; k < 3; ++k) m.colors.push_back(static_cast<uint8_t>((v * 7 + k * 50) % 256));
    std::vector<float> c(classes.size(), 0.0f);
    if (v % 10 != 3) {
      float sum = 0;
      for (float& x : c) sum += (x = 0.1f * unit(rng));
      const size_t peak = pick_class(rng);
      c[peak] += 1.0f;
      sum += 1.0f;
      for (float& x : c) x /= sum;
      if (v % 17 == 5) c[(peak + 1) % c.size()] = c[peak];  // a tie
    }
    m.class_confidences.insert(m.class_confidences.end(), c.begin(), c.end());
    m.reliability.push_back(unit(rng));
  }
  // Triangles over neighbouring vertices, so labels repeat within some.
  std::uniform_int_distribution<uint32_t> pick(0, static_cast<uint32_t>(vertices - 3));
  for (size_t t = 0; t < triangles; ++t) {
    const uint32_t a = pick(rng), odd = static_cast<uint32_t>(t % 2);
    m.indices.insert(m.indices.end(), {a, a + 1 + odd, a + 2 - odd});
  }
  return m;
}

ClassSet three_classes() {
  return ClassSet("three", {{5, "chair", {10, 20, 30}}, {9, "window", {40, 50, 60}}, {40, "otherprop", {70, 80, 90}}});
}

// --- labels -----------------------------------------------------------------

TEST(VertexLabels, ArgmaxFirstOnTiesZeroWhenUnobserved) {
  engine::TriangleMesh m;
  m.positions.assign(3 * 5, 0.0f);
  m.class_count = 3;
  m.class_confidences = {0.1f, 0.7f, 0.2f,   // window
                         0.4f, 0.4f, 0.2f,   // tie: chair, listed first
                         0.0f, 0.0f, 0.0f,   // never observed
                         0.0f, 0.0f, 0.3f,   // otherprop
                         0.0f, 0.2f, 0.2f};  // tie past the first class: window
  const host::VertexLabels l = host::label_vertices(m, three_classes());
  EXPECT_EQ(l.ids, (std::vector<uint16_t>{9, 5, 0, 40, 9}));
  EXPECT_EQ(l.confidences, (std::vector<float>{0.7f, 0.4f, 0.0f, 0.3f, 0.2f}));
  EXPECT_EQ(host::palette_colors(l.ids, three_classes()),
            (std::vector<uint8_t>{40, 50, 60, 10, 20, 30, 0, 0, 0, 70, 80, 90, 40, 50, 60}));
}

TEST(VertexLabels, RefusesWhatIsNotALabelledMesh) {
  const ClassSet classes = three_classes();
  auto expect_refused = [&](const engine::TriangleMesh& m, const ClassSet& c, const std::string& part) {
    try {
      host::label_vertices(m, c);
      ADD_FAILURE() << "expected a refusal mentioning " << part;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  engine::TriangleMesh m;
  m.positions.assign(6, 0.0f);
  expect_refused(m, classes, "class_count 0");
  m.class_count = 2;
  m.class_confidences.assign(4, 0.5f);
  expect_refused(m, classes, "has 3 classes");
  m.class_count = 3;
  m.class_confidences.assign(5, 0.5f);
  expect_refused(m, classes, "5 class confidences for 2 vertices");
  m.class_confidences.assign(6, 0.5f);
  m.class_confidences[4] = std::numeric_limits<float>::quiet_NaN();
  expect_refused(m, classes, "vertex 1: the confidence of class 'window' is not finite");
  m.class_confidences[4] = 0.5f;
  const ClassSet with_zero("zero", {{0, "void", {1, 2, 3}}, {9, "window", {4, 5, 6}}, {40, "otherprop", {7, 8, 9}}});
  expect_refused(m, with_zero, "class 'void' has id 0");
  EXPECT_THROW(host::check_labelled_classes(with_zero), std::invalid_argument);
  EXPECT_NO_THROW(host::check_labelled_classes(ClassSet::nyu40()));
  EXPECT_THROW(host::palette_colors({9, 11}, classes), std::invalid_argument);  // 11 is not in the set
}

TEST(VertexLabels, TriangleGoesToTheMajorityElseItsFirstVertex) {
  engine::TriangleMesh m;
  m.positions.assign(3 * 4, 0.0f);
  const std::vector<uint16_t> ids = {5, 9, 40, 9};
  m.indices = {0, 1, 3,   // 9 twice, first vertex 5: window
               1, 3, 0,   // 9 twice: window
               0, 1, 2,   // all differ: the first vertex's, chair
               2, 0, 1,   // all differ: otherprop
               3, 3, 1};  // all window
  EXPECT_EQ(host::triangle_labels(m, ids), (std::vector<uint16_t>{9, 9, 5, 40, 9}));
  m.indices.push_back(4);
  m.indices.push_back(0);
  m.indices.push_back(0);
  EXPECT_THROW(host::triangle_labels(m, ids), std::invalid_argument);
}

TEST(VertexLabels, ColorModes) {
  EXPECT_EQ(host::parse_color_mode("classes"), host::ColorMode::classes);
  EXPECT_EQ(host::parse_color_mode("rgb"), host::ColorMode::rgb);
  EXPECT_STREQ(host::color_mode_name(host::ColorMode::rgb), "rgb");
  try {
    host::parse_color_mode("labels");
    ADD_FAILURE() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'classes'"), std::string::npos) << e.what();
  }
}

// --- PLY --------------------------------------------------------------------

TEST_F(LabelledExport, PlyRoundTripsLabelsAndConfidences) {
  const ClassSet classes = ClassSet::scannet20();
  const engine::TriangleMesh mesh = labelled_mesh(3000, 5000, classes, 11);
  const host::VertexLabels expected = host::label_vertices(mesh, classes);
  const fs::path path = dir_ / "labels.ply";
  host::write_labelled_ply(path, mesh, classes);
  EXPECT_FALSE(fs::exists(dir_ / "labels.ply.partial"));

  host::VertexLabels back;
  const engine::TriangleMesh m = host::read_ply(path, &back);
  expect_same_bits(m.positions, mesh.positions);
  expect_same_bits(m.normals, mesh.normals);
  EXPECT_EQ(m.indices, mesh.indices);
  EXPECT_EQ(back.ids, expected.ids);
  expect_same_bits(back.confidences, expected.confidences);
  EXPECT_EQ(m.colors, host::palette_colors(expected.ids, classes));
  // Some of every kind: unobserved vertices, and most classes.
  EXPECT_GT(std::count(back.ids.begin(), back.ids.end(), host::kNoClassLabel), 200);
  EXPECT_EQ(std::set<uint16_t>(back.ids.begin(), back.ids.end()).size(), 21u);

  const std::string bytes = read_bytes(path);
  EXPECT_NE(bytes.find("property uchar blue\nproperty ushort label\nproperty float confidence\nelement face 5000\n"),
            std::string::npos);

  // ScanNet's own labels.ply reader (what `semfuse eval` uses) takes it.
  const host::ScanNetLabeledMesh scannet = host::read_scannet_labels_ply(path);
  EXPECT_EQ(scannet.labels, expected.ids);
  EXPECT_EQ(scannet.mesh.indices, mesh.indices);

  // rgb keeps the camera colour.
  host::write_labelled_ply(path, mesh, classes, host::ColorMode::rgb);
  EXPECT_EQ(host::read_ply(path).colors, mesh.colors);
}

TEST_F(LabelledExport, PlainPlyLayoutIsUnchanged) {
  const engine::TriangleMesh mesh = labelled_mesh(10, 4, three_classes(), 1);
  host::write_ply(dir_ / "plain.ply", mesh);
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment written by semfuse\nelement vertex 10\n"
      "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nelement face 4\n"
      "property list uchar uint vertex_indices\nend_header\n";
  const std::string bytes = read_bytes(dir_ / "plain.ply");
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  EXPECT_EQ(bytes.size(), header.size() + 10 * 27 + 4 * 13);
  host::VertexLabels labels;
  labels.ids = {1};
  const engine::TriangleMesh back = host::read_ply(dir_ / "plain.ply", &labels);
  EXPECT_EQ(back.colors, mesh.colors);
  EXPECT_TRUE(labels.ids.empty());
  EXPECT_TRUE(labels.confidences.empty());
}

TEST_F(LabelledExport, ReadPlyTakesScanNetLabelsPly) {
  host::ScanNetMesh mesh;
  mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  mesh.indices = {0, 1, 2, 1, 3, 2};
  const fs::path path = dir_ / "scene_vh_clean_2.labels.ply";
  host::write_scannet_labels_ply(path, mesh, std::vector<uint16_t>{1, 39, 0, 5});
  host::VertexLabels labels;
  const engine::TriangleMesh back = host::read_ply(path, &labels);
  EXPECT_EQ(back.positions, mesh.positions);
  EXPECT_EQ(back.indices, mesh.indices);
  EXPECT_EQ(labels.ids, (std::vector<uint16_t>{1, 39, 0, 5}));
  EXPECT_TRUE(labels.confidences.empty());
  EXPECT_TRUE(back.normals.empty());
}

TEST_F(LabelledExport, PlyErrorsNameTheFile) {
  const ClassSet classes = three_classes();
  engine::TriangleMesh mesh = labelled_mesh(10, 4, classes, 2);
  mesh.class_confidences.pop_back();
  const fs::path path = dir_ / "bad.ply";
  try {
    host::write_labelled_ply(path, mesh, classes);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ": cannot write PLY: 29 class confidences"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(dir_ / "bad.ply.partial"));

  // A face list of another type than the reader can take.
  std::ofstream(path, std::ios::binary) << "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
                                           "property float y\nproperty float z\nelement face 0\n"
                                           "property list uchar ushort vertex_indices\nend_header\n";
  try {
    host::read_ply(path);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ": faces must be one list"), std::string::npos) << e.what();
  }
}

// A NUL byte (or a line break) in what a PLY says is written escaped in the
// message, which it used to cut short (issue 21): the whole message
// arrives, on one line.
TEST_F(LabelledExport, PlyMessagesEscapeControlBytes) {
  const std::string header = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                             "property float z\n";
  struct Case {
    std::string name, bytes, message_end;
  };
  const std::vector<Case> cases = {
      {"token.ply", header + "end_header\n1 2" + std::string("\0x", 2) + "\a3\n",
       ": vertex 0 of 1: '2\\x00x\\x073' is not a number"},
      {"keyword.ply", header + "comm" + std::string(1, '\0') + "ent\x1b[31m red\nend_header\n1 2 3\n",
       "unknown keyword 'comm\\x00ent\\x1b[31m'"},
      {"type.ply", header + "property fl\\oat w\nend_header\n1 2 3 4\n", "unknown property type 'fl\\\\oat'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path path = dir_ / c.name;
    std::ofstream(path, std::ios::binary) << c.bytes;
    try {
      host::read_ply_contents(path, {{"vertex", {"x", "y", "z"}}});
      ADD_FAILURE() << "expected an error";
    } catch (const host::ScanError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find(path.string() + ": "), 0u) << message;
      EXPECT_TRUE(message.ends_with(c.message_end)) << message;
      EXPECT_EQ(std::strlen(e.what()), message.size()) << message;
      EXPECT_EQ(message.find_first_of(std::string("\n\r\x1b", 3)), std::string::npos) << message;
    }
  }
}

// Counts no file could hold (issue 21: 6148914691236517206 vertices of a
// labelled mesh's 33 bytes made nv * stride wrap to 22 bytes, and the reader
// ran on past its buffer). Each must fail at once with one line naming the file.
TEST_F(LabelledExport, ReadPlyRefusesCountsTheFileCannotHold) {
  const std::string vertex_properties =
      "property float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
      "property float nz\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property ushort label\nproperty float confidence\n";
  const std::string face_list = "property list uchar uint vertex_indices\nend_header\n";
  struct Case {
    std::string name, bytes, what;
  };
  const std::vector<Case> cases = {
      {"vertices.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 6148914691236517206\n" + vertex_properties +
           "element face 0\n" + face_list + std::string(22, '\0'),
       "truncated PLY: the data ends in vertex 0 of 6148914691236517206"},
      // Face records have no fixed size; one vertex, then a face that ends early.
      {"faces.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 1\n" + vertex_properties +
           "element face 6148914691236517206\n" + face_list + std::string(33, '\0') + std::string(1, '\3') +
           std::string(12, '\0'),
       "truncated PLY: the data ends in face 1 of 6148914691236517206"},
      {"sizes.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\n" + vertex_properties +
           "element face 18446744073709551615\n" + face_list,
       "truncated PLY: the data ends in vertex 0 of 18446744073709551615"},
      // Not a count, but the same rule: a folder named like a mesh is said so.
      {"folder.ply", "", "is a folder, not a PLY file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path path = dir_ / c.name;
    if (c.bytes.empty()) {
      fs::create_directories(path);
    } else {
      std::ofstream(path, std::ios::binary) << c.bytes;
    }
    try {
      host::read_ply(path);
      ADD_FAILURE() << "expected an error";
    } catch (const host::ScanError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find(path.string() + ": "), 0u) << message;
      EXPECT_NE(message.find(c.what), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

// Coordinates, normals and confidences in double (as Open3D writes them), an
// int label, a property read_ply does not take, int face indices: each comes
// out in the mesh's own types, and a negative index is named as such.
TEST_F(LabelledExport, ReadPlyConvertsOtherTypes) {
  auto raw = [](const auto& v) { return std::string(reinterpret_cast<const char*>(&v), sizeof(v)); };
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
      "property double x\nproperty double y\nproperty double z\nproperty short flags\n"
      "property double nx\nproperty double ny\nproperty double nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property int label\nproperty double confidence\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  std::string vertices;
  for (int v = 0; v < 3; ++v) {
    for (double c : {0.1 * v, -1.0 * v, 1e-3}) vertices += raw(c);
    vertices += raw(int16_t(-1));
    for (double c : {0.0, 0.6, -0.8}) vertices += raw(c);
    for (int c = 1; c <= 3; ++c) vertices += raw(uint8_t(c * v));
    vertices += raw(int32_t(7 * v));
    vertices += raw(0.5 + 0.25 * v);
  }
  auto face = [&](int32_t a, int32_t b, int32_t c) { return raw(uint8_t(3)) + raw(a) + raw(b) + raw(c); };
  const fs::path path = dir_ / "doubles.ply";
  std::ofstream(path, std::ios::binary) << header << vertices << face(2, 1, 0);

  host::VertexLabels labels;
  const engine::TriangleMesh mesh = host::read_ply(path, &labels);
  std::vector<float> positions, normals;
  for (int v = 0; v < 3; ++v) {
    for (double c : {0.1 * v, -1.0 * v, 1e-3}) positions.push_back(static_cast<float>(c));
    for (float c : {0.0f, 0.6f, -0.8f}) normals.push_back(c);
  }
  EXPECT_EQ(mesh.positions, positions);
  EXPECT_EQ(mesh.normals, normals);
  EXPECT_EQ(mesh.colors, (std::vector<uint8_t>{0, 0, 0, 1, 2, 3, 2, 4, 6}));
  EXPECT_EQ(mesh.indices, (std::vector<uint32_t>{2, 1, 0}));
  EXPECT_EQ(labels.ids, (std::vector<uint16_t>{0, 7, 14}));
  EXPECT_EQ(labels.confidences, (std::vector<float>{0.5f, 0.75f, 1.0f}));

  std::ofstream(path, std::ios::binary) << header << vertices << face(2, -1, 0);
  try {
    host::read_ply(path);
    ADD_FAILURE() << "expected an error";
  } catch (const host::ScanError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": face 0: index -1 out of range (3 vertices)");
  }
}

// --- glTF -------------------------------------------------------------------

TEST_F(LabelledExport, GlbRoundTripsWithOneNodePerClass) {
  const ClassSet classes = ClassSet::scannet20();
  engine::TriangleMesh mesh = labelled_mesh(4000, 7000, classes, 12);
  // Take sofa (id 6) out of the mesh altogether: it must get no node.
  for (size_t v = 0; v < mesh.vertex_count(); ++v) mesh.class_confidences[v * 20 + 5] = 0.0f;
  const host::VertexLabels labels = host::label_vertices(mesh, classes);
  const std::vector<uint16_t> triangle_class = host::triangle_labels(mesh, labels.ids);
  const json extras = {{"parameters", {{"voxel_size", 0.02f}}}};
  const fs::path path = dir_ / "mesh.glb";
  host::write_labelled_glb(path, mesh, classes, host::ColorMode::classes, extras);
  EXPECT_FALSE(fs::exists(dir_ / "mesh.glb.partial"));

  const host::GlbContents back = host::read_glb(path);
  // The vertices once, in order, exactly.
  expect_same_bits(back.mesh.positions, mesh.positions);
  expect_same_bits(back.mesh.normals, mesh.normals);
  EXPECT_EQ(back.mesh.colors, host::palette_colors(labels.ids, classes));
  EXPECT_EQ(back.labels.ids, labels.ids);
  expect_same_bits(back.labels.confidences, labels.confidences);

  // One node per class that owns triangles, in set order, then unlabelled;
  // each holds exactly its class's triangles, in mesh order.
  std::vector<std::pair<uint16_t, std::string>> groups;
  for (const host::ClassInfo& c : classes.classes()) groups.emplace_back(c.id, c.name);
  groups.emplace_back(host::kNoClassLabel, host::kNoClassName);
  size_t node = 0, triangles = 0;
  for (const auto& [id, name] : groups) {
    std::vector<uint32_t> expected;
    for (size_t t = 0; t < triangle_class.size(); ++t) {
      if (triangle_class[t] == id) expected.insert(expected.end(), mesh.indices.begin() + 3 * t, mesh.indices.begin() + 3 * t + 3);
    }
    if (expected.empty()) {
      EXPECT_EQ(id, 6) << name << " owns no triangle";
      continue;
    }
    ASSERT_LT(node, back.nodes.size());
    const host::GlbNode& n = back.nodes[node++];
    EXPECT_EQ(n.name, name);
    EXPECT_EQ(n.extras, json({{"class_id", id}, {"class_name", name}}));
    EXPECT_EQ(n.first_triangle, triangles);
    ASSERT_EQ(n.triangle_count, expected.size() / 3) << name;
    const std::vector<uint32_t> got(back.mesh.indices.begin() + 3 * n.first_triangle,
                                    back.mesh.indices.begin() + 3 * (n.first_triangle + n.triangle_count));
    EXPECT_EQ(got, expected) << name;
    triangles += n.triangle_count;
  }
  EXPECT_EQ(node, back.nodes.size());
  EXPECT_EQ(node, 20u);  // 19 classes and the unlabelled triangles
  EXPECT_EQ(triangles, mesh.triangle_count());

  // The class table: every class of the set with its counts and node.
  EXPECT_EQ(back.extras["parameters"], extras["parameters"]);
  const json& table = back.extras["classes"];
  EXPECT_EQ(table["set"], "scannet20");
  EXPECT_EQ(table["color_mode"], "classes");
  ASSERT_EQ(table["table"].size(), 20u);
  size_t vertices = 0;
  for (size_t k = 0; k < 20; ++k) {
    const json& row = table["table"][k];
    EXPECT_EQ(row["id"], classes[k].id);
    EXPECT_EQ(row["name"], classes[k].name);
    EXPECT_EQ(row["color"], json({classes[k].color[0], classes[k].color[1], classes[k].color[2]}));
    EXPECT_EQ(row["vertices"].get<size_t>(), static_cast<size_t>(std::count(labels.ids.begin(), labels.ids.end(), classes[k].id)));
    EXPECT_EQ(row["triangles"].get<size_t>(),
              static_cast<size_t>(std::count(triangle_class.begin(), triangle_class.end(), classes[k].id)));
    if (classes[k].id == 6) {
      EXPECT_FALSE(row.contains("node"));
      EXPECT_EQ(row["vertices"], 0);
    } else {
      EXPECT_EQ(back.nodes[row["node"].get<size_t>()].name, classes[k].name);
    }
    vertices += row["vertices"].get<size_t>();
  }
  const json& none = table["unlabelled"];
  EXPECT_EQ(none["id"], 0);
  EXPECT_EQ(none["color"], json({0, 0, 0}));
  EXPECT_EQ(vertices + none["vertices"].get<size_t>(), mesh.vertex_count());
  EXPECT_EQ(back.nodes[none["node"].get<size_t>()].name, "unlabelled");
}

TEST_F(LabelledExport, GlbLayoutSharesVerticesAndUsesAllowedTypes) {
  const ClassSet classes = three_classes();
  const engine::TriangleMesh mesh = labelled_mesh(300, 500, classes, 13);
  const fs::path path = dir_ / "mesh.glb";
  host::write_labelled_glb(path, mesh, classes);
  const json doc = glb_json(path);
  ASSERT_EQ(doc["nodes"].size(), 4u);  // 3 classes and unlabelled
  ASSERT_EQ(doc["meshes"].size(), 4u);
  const json& first = doc["meshes"][0]["primitives"][0];
  for (const json& m : doc["meshes"]) {
    ASSERT_EQ(m["primitives"].size(), 1u);
    EXPECT_EQ(m["primitives"][0]["attributes"], first["attributes"]);  // one set of vertices
    EXPECT_EQ(m["primitives"][0]["material"], first["material"]);
  }
  // POSITION NORMAL COLOR_0 _LABEL _CONFIDENCE once, one index accessor per node.
  EXPECT_EQ(doc["accessors"].size(), 5u + 4u);
  const json& label = doc["accessors"][first["attributes"]["_LABEL"].get<int>()];
  EXPECT_EQ(label["componentType"], 5123);  // UNSIGNED_SHORT: custom attributes may not be UNSIGNED_INT
  EXPECT_EQ(label["type"], "SCALAR");
  EXPECT_FALSE(label.value("normalized", false));
  EXPECT_EQ(doc["bufferViews"][label["bufferView"].get<int>()]["byteStride"], 4);
  const json& confidence = doc["accessors"][first["attributes"]["_CONFIDENCE"].get<int>()];
  EXPECT_EQ(confidence["componentType"], 5126);
  EXPECT_EQ(confidence["type"], "SCALAR");
  EXPECT_EQ(doc["nodes"][0]["name"], "chair");
  EXPECT_EQ(doc["nodes"][3]["name"], "unlabelled");
  EXPECT_EQ(doc["scenes"][0]["nodes"], json::array({0, 1, 2, 3}));
}

TEST_F(LabelledExport, GlbRgbKeepsCameraColour) {
  const ClassSet classes = three_classes();
  engine::TriangleMesh mesh = labelled_mesh(100, 150, classes, 14);
  host::write_labelled_glb(dir_ / "rgb.glb", mesh, classes, host::ColorMode::rgb);
  const host::GlbContents back = host::read_glb(dir_ / "rgb.glb");
  EXPECT_EQ(back.mesh.colors, mesh.colors);
  EXPECT_EQ(back.extras["classes"]["color_mode"], "rgb");
  EXPECT_EQ(back.labels.ids, host::label_vertices(mesh, classes).ids);
  // Without camera colours there is no COLOR_0 at all.
  mesh.colors.clear();
  host::write_labelled_glb(dir_ / "rgb.glb", mesh, classes, host::ColorMode::rgb);
  EXPECT_TRUE(host::read_glb(dir_ / "rgb.glb").mesh.colors.empty());
}

TEST_F(LabelledExport, GlbWithoutTrianglesKeepsTheTable) {
  const ClassSet classes = three_classes();
  engine::TriangleMesh mesh = labelled_mesh(10, 1, classes, 15);
  mesh.indices.clear();
  host::write_labelled_glb(dir_ / "empty.glb", mesh, classes);
  const host::GlbContents back = host::read_glb(dir_ / "empty.glb");
  EXPECT_EQ(back.mesh.vertex_count(), 0u);
  EXPECT_TRUE(back.nodes.empty());
  ASSERT_EQ(back.extras["classes"]["table"].size(), 3u);
  EXPECT_EQ(back.extras["classes"]["table"][0]["triangles"], 0);
  EXPECT_FALSE(back.extras["classes"]["table"][0].contains("node"));
}

TEST_F(LabelledExport, GlbErrorsNameTheFileAndLeaveNothing) {
  const ClassSet classes = three_classes();
  const engine::TriangleMesh mesh = labelled_mesh(10, 4, classes, 16);
  const fs::path path = dir_ / "bad.glb";
  auto expect_error = [&](const engine::TriangleMesh& m, const ClassSet& c, const json& extras, const std::string& part) {
    try {
      host::write_labelled_glb(path, m, c, host::ColorMode::classes, extras);
      ADD_FAILURE() << "expected an error mentioning " << part;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string() + ": cannot write glTF: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(dir_ / "bad.glb.partial"));
  };
  expect_error(mesh, classes, {{"classes", "mine"}}, "\"classes\"");
  expect_error(mesh, ClassSet::scannet20(), nullptr, "has 20 classes");
  engine::TriangleMesh bad = mesh;
  bad.indices.back() = 10;
  expect_error(bad, classes, nullptr, "refers to vertex 10 of 10");
  bad = mesh;
  bad.class_count = 0;
  expect_error(bad, classes, nullptr, "no class confidences");
}

TEST_F(LabelledExport, ReaderRejectsLabelsOfTheWrongType) {
  // _LABEL as float: not what the writer makes, refused with what it must be.
  host::GltfBuilder gltf("test");
  const std::vector<float> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<float> labels = {1, 2, 3};
  host::GltfBuilder::Primitive p;
  p.attributes["POSITION"] = gltf.add_attribute("POSITION", std::span(positions), 3, true);
  p.attributes["_LABEL"] = gltf.add_attribute("_LABEL", std::span(labels), 1, false);
  gltf.add_mesh_node("mesh", {p});
  const fs::path path = dir_ / "float-labels.glb";
  gltf.write(path);
  try {
    host::read_glb(path);
    ADD_FAILURE() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() + ": mesh 0 primitive 0: _LABEL must be"), std::string::npos)
        << e.what();
  }
}

// --- .npy -------------------------------------------------------------------

// binary16 bits to float, the plain way: sign, exponent, mantissa.
float half_to_float(uint16_t h) {
  const int sign = h >> 15, exponent = (h >> 10) & 31, mantissa = h & 1023;
  float v;
  if (exponent == 0) {
    v = std::ldexp(static_cast<float>(mantissa), -24);
  } else if (exponent == 31) {
    v = mantissa ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
  } else {
    v = std::ldexp(static_cast<float>(1024 + mantissa), exponent - 25);
  }
  return sign ? -v : v;
}

TEST(Npy, HalfRoundsToNearestEven) {
  EXPECT_EQ(host::float_to_half(0.0f), 0x0000);
  EXPECT_EQ(host::float_to_half(-0.0f), 0x8000);
  EXPECT_EQ(host::float_to_half(1.0f), 0x3c00);
  EXPECT_EQ(host::float_to_half(0.5f), 0x3800);
  EXPECT_EQ(host::float_to_half(-2.0f), 0xc000);
  EXPECT_EQ(host::float_to_half(1.0f / 3.0f), 0x3555);
  EXPECT_EQ(host::float_to_half(65504.0f), 0x7bff);
  EXPECT_EQ(host::float_to_half(65519.0f), 0x7bff);
  EXPECT_EQ(host::float_to_half(65520.0f), 0x7c00);  // the tie above the largest half goes to infinity
  EXPECT_EQ(host::float_to_half(1e10f), 0x7c00);
  EXPECT_EQ(host::float_to_half(std::numeric_limits<float>::infinity()), 0x7c00);
  EXPECT_EQ(host::float_to_half(-std::numeric_limits<float>::infinity()), 0xfc00);
  EXPECT_EQ(host::float_to_half(std::numeric_limits<float>::quiet_NaN()) & 0x7e00, 0x7e00);
  EXPECT_EQ(host::float_to_half(std::ldexp(1.0f, -14)), 0x0400);  // smallest normal
  EXPECT_EQ(host::float_to_half(std::ldexp(1.0f, -24)), 0x0001);  // smallest subnormal
  EXPECT_EQ(host::float_to_half(std::ldexp(1.0f, -25)), 0x0000);  // tie: to the even zero
  EXPECT_EQ(host::float_to_half(std::ldexp(1.5f, -25)), 0x0001);
  EXPECT_EQ(host::float_to_half(std::ldexp(1.0f, -26)), 0x0000);
  EXPECT_EQ(host::float_to_half(std::numeric_limits<float>::denorm_min()), 0x0000);
  EXPECT_EQ(host::float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3c00);      // tie: even
  EXPECT_EQ(host::float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);  // tie: even, upwards

  // Every finite half converts back to itself, and the midpoint between
  // neighbours (exact in float) goes to the one with an even mantissa; just
  // off the midpoint goes to the nearer one.
  for (uint32_t h = 0; h < 0x7c00; ++h) {
    for (const uint16_t sign : {uint16_t{0}, uint16_t{0x8000}}) {
      const uint16_t bits = static_cast<uint16_t>(h | sign);
      const float v = half_to_float(bits);
      ASSERT_EQ(host::float_to_half(v), bits) << std::hex << bits;
      const float next = half_to_float(static_cast<uint16_t>(bits + 1));  // 0x7c00 | sign: infinity
      const float mid = h + 1 == 0x7c00 ? std::copysign(65520.0f, v) : 0.5f * (v + next);
      const uint16_t even = (h & 1) ? static_cast<uint16_t>(bits + 1) : bits;
      ASSERT_EQ(host::float_to_half(mid), even) << std::hex << bits;
      ASSERT_EQ(host::float_to_half(std::nextafter(mid, v)), bits) << std::hex << bits;
      ASSERT_EQ(host::float_to_half(std::nextafter(mid, 2 * next)), static_cast<uint16_t>(bits + 1)) << std::hex << bits;
    }
  }
}

TEST_F(LabelledExport, NpyHeaderIsFormatOneAligned) {
  for (const size_t rows : {size_t{0}, size_t{7}, size_t{123456789}}) {
    const std::string h = host::npy_header(rows, 20, host::NpyFloat::float32);
    ASSERT_GE(h.size(), 10u);
    EXPECT_EQ(h.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
    const size_t length = static_cast<uint8_t>(h[8]) | (static_cast<uint8_t>(h[9]) << 8);
    EXPECT_EQ(h.size(), 10 + length);
    EXPECT_EQ(h.size() % 64, 0u);
    EXPECT_EQ(h.back(), '\n');
    const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(rows) + ", 20), }";
    EXPECT_EQ(h.substr(10, dict.size()), dict);
    EXPECT_EQ(h.find_first_not_of(' ', 10 + dict.size()), h.size() - 1);
  }
  EXPECT_NE(host::npy_header(3, 2, host::NpyFloat::float16).find("'descr': '<f2'"), std::string::npos);

  const std::vector<float> values = {0.25f, -1.0f, 3.5f, 1.0f / 3.0f, 0.0f, 7.0f};
  host::write_npy(dir_ / "a.npy", values, 3, 2, host::NpyFloat::float32);
  const std::string f32 = read_bytes(dir_ / "a.npy");
  const std::string h32 = host::npy_header(3, 2, host::NpyFloat::float32);
  ASSERT_EQ(f32.size(), h32.size() + 24);
  EXPECT_EQ(f32.substr(0, h32.size()), h32);
  EXPECT_EQ(std::memcmp(f32.data() + h32.size(), values.data(), 24), 0);
  host::write_npy(dir_ / "b.npy", values, 3, 2, host::NpyFloat::float16);
  const std::string f16 = read_bytes(dir_ / "b.npy");
  const size_t h16 = host::npy_header(3, 2, host::NpyFloat::float16).size();
  ASSERT_EQ(f16.size(), h16 + 12);
  for (size_t i = 0; i < values.size(); ++i) {
    uint16_t bits;
    std::memcpy(&bits, f16.data() + h16 + 2 * i, 2);
    EXPECT_EQ(bits, host::float_to_half(values[i])) << i;
  }
  EXPECT_THROW(host::write_npy(dir_ / "c.npy", values, 2, 2, host::NpyFloat::float32), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir_ / "c.npy"));
}

// --- the output set ---------------------------------------------------------

TEST_F(LabelledExport, OutputsAreOneSetWithProbabilities) {
  const ClassSet classes = ClassSet::scannet20();
  const engine::TriangleMesh mesh = labelled_mesh(500, 800, classes, 17);
  const fs::path out = dir_ / "out";
  host::LabelledOutputOptions options;
  options.export_probs = true;
  const host::LabelledOutputFiles files =
      host::write_labelled_outputs(out, mesh, classes, options, {{"parameters", {{"frames", "all"}}}});
  EXPECT_EQ(files.ply, out / "mesh.ply");
  EXPECT_EQ(files.glb, out / "mesh.glb");
  EXPECT_EQ(files.probs, out / "mesh.probs.npy");
  EXPECT_EQ(files.probs_table, out / "mesh.probs.json");
  // The mesh carries W(v): mesh.reliability.npy joins the set (semfuse crf's input).
  ASSERT_EQ(mesh.reliability.size(), 500u);
  EXPECT_EQ(files.reliability, out / "mesh.reliability.npy");
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
    ++entries;
  }
  EXPECT_EQ(entries, 5u);
  const std::string reliability = read_bytes(files.reliability);
  const std::string reliability_header = host::npy_header(500, 1, host::NpyFloat::float32);
  ASSERT_EQ(reliability.size(), reliability_header.size() + 500 * 4);
  EXPECT_EQ(std::memcmp(reliability.data() + reliability_header.size(), mesh.reliability.data(), 500 * 4), 0);

  const host::VertexLabels labels = host::label_vertices(mesh, classes);
  host::VertexLabels ply_labels;
  host::read_ply(files.ply, &ply_labels);
  EXPECT_EQ(ply_labels.ids, labels.ids);
  const host::GlbContents glb = host::read_glb(files.glb);
  EXPECT_EQ(glb.labels.ids, labels.ids);
  EXPECT_EQ(glb.extras["parameters"]["frames"], "all");

  const std::string npy = read_bytes(files.probs);
  const std::string header = host::npy_header(500, 20, host::NpyFloat::float32);
  ASSERT_EQ(npy.size(), header.size() + 500 * 20 * 4);
  EXPECT_EQ(npy.substr(0, header.size()), header);
  EXPECT_EQ(std::memcmp(npy.data() + header.size(), mesh.class_confidences.data(), 500 * 20 * 4), 0);
  std::ifstream table_file(files.probs_table);
  const json table = json::parse(table_file);
  EXPECT_EQ(table["array"], "mesh.probs.npy");
  EXPECT_EQ(table["dtype"], "float32");
  EXPECT_EQ(table["shape"], json({500, 20}));
  ASSERT_EQ(table["classes"].size(), 20u);
  EXPECT_EQ(table["classes"][14], json({{"column", 14}, {"id", 24}, {"name", "refrigerator"},
                                        {"color", {classes[14].color[0], classes[14].color[1], classes[14].color[2]}}}));

  // float16 on request.
  options.probs_type = host::NpyFloat::float16;
  host::write_labelled_outputs(out, mesh, classes, options);
  EXPECT_EQ(fs::file_size(files.probs), host::npy_header(500, 20, host::NpyFloat::float16).size() + 500 * 20 * 2);
}

// Overwrites one float of a .glb's attribute `name` (the first primitive
// showing it): element `element`, component `component`.
void patch_glb_float(const fs::path& path, const std::string& name, size_t element, int component, float value) {
  std::string glb = read_bytes(path);
  uint32_t json_length = 0;
  std::memcpy(&json_length, glb.data() + 12, 4);
  const json doc = json::parse(glb.substr(20, json_length));
  const int accessor = doc["meshes"][0]["primitives"][0]["attributes"][name].get<int>();
  const json& a = doc["accessors"][accessor];
  const json& view = doc["bufferViews"][a["bufferView"].get<int>()];
  const size_t stride = view.value("byteStride", size_t(12));
  const size_t at = 20 + json_length + 8 + view.value("byteOffset", size_t(0)) + a.value("byteOffset", size_t(0)) +
                    element * stride + 4 * size_t(component);
  std::memcpy(glb.data() + at, &value, 4);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << glb;
}

// semfuse crf's input folder, checked as it is read (issue 21: NaN, -5 and
// 1e30 probabilities were refined; a NaN weight ran the whole CRF and then
// blamed the output folder; a NORMAL of 1e30 said "CRF features out of
// range"): one line naming the file, the row and what is wrong.
TEST_F(LabelledExport, CrfInputValuesAreCheckedWhereRead) {
  const ClassSet classes = three_classes();
  const engine::TriangleMesh mesh = labelled_mesh(40, 60, classes, 5);
  host::LabelledOutputOptions options;
  options.colors = host::ColorMode::rgb;
  options.export_probs = true;
  const fs::path in = dir_ / "in";
  auto write_folder = [&] { host::write_labelled_outputs(in, mesh, classes, options, {{"semantics", {{"color", "rgb"}}}}); };
  write_folder();
  const host::LabelledFolder good = host::read_labelled_folder(in, 0.5f);
  EXPECT_EQ(good.mesh.class_confidences, mesh.class_confidences);
  EXPECT_EQ(good.mesh.reliability, mesh.reliability);

  auto expect_error = [&](const fs::path& file, const std::string& what) {
    try {
      host::read_labelled_folder(in, 0.5f);
      ADD_FAILURE() << "expected an error for " << what;
    } catch (const host::ScanError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find(file.string() + ": "), 0u) << message;
      EXPECT_NE(message.find(what), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const auto& [value, text] : {std::pair{nan, "nan"}, std::pair{-5.0f, "-5"}, std::pair{1e30f, "1e+30"},
                                    std::pair{1.5f, "1.5"}}) {
    std::vector<float> probs = mesh.class_confidences;
    probs[7 * 3 + 1] = value;
    host::write_npy(in / "mesh.probs.npy", probs, 40, 3, host::NpyFloat::float32);
    expect_error(in / "mesh.probs.npy",
                 std::string("row 7 (a vertex of mesh.glb), column 1 (class window): ") + text +
                     " is not a probability in 0 .. 1");
  }
  write_folder();
  for (const auto& [value, text] : {std::pair{nan, "nan"}, std::pair{-1.0f, "-1"},
                                    std::pair{std::numeric_limits<float>::infinity(), "inf"}}) {
    std::vector<float> weights = mesh.reliability;
    weights[12] = value;
    host::write_npy(in / "mesh.reliability.npy", weights, 40, 1, host::NpyFloat::float32);
    expect_error(in / "mesh.reliability.npy",
                 std::string("row 12 (a vertex of mesh.glb): ") + text + " is not a reliability weight");
  }
  write_folder();
  patch_glb_float(in / "mesh.glb", "NORMAL", 9, 2, 1e30f);
  expect_error(in / "mesh.glb", "vertex 9's NORMAL (");
  expect_error(in / "mesh.glb", ", 1e+30) is not of unit length");
  write_folder();
  patch_glb_float(in / "mesh.glb", "POSITION", 3, 0, nan);
  expect_error(in / "mesh.glb", "vertex 3's POSITION (nan, ");
  write_folder();
  patch_glb_float(in / "mesh.glb", "POSITION", 3, 1, -2e6f);
  expect_error(in / "mesh.glb", "vertex 3's POSITION (");
  expect_error(in / "mesh.glb", ", -2000000, ");
  expect_error(in / "mesh.glb", ") is not within 1000000 m of the origin");
}

TEST_F(LabelledExport, FailedSetLeavesEarlierFilesWhole) {
  const ClassSet classes = three_classes();
  const engine::TriangleMesh mesh = labelled_mesh(50, 60, classes, 18);
  const fs::path out = dir_ / "out";
  host::LabelledOutputOptions options;
  options.export_probs = true;
  host::write_labelled_outputs(out, mesh, classes, options);
  const std::string ply = read_bytes(out / "mesh.ply"), glb = read_bytes(out / "mesh.glb");

  auto expect_error = [&](const engine::TriangleMesh& m, const ClassSet& c, const host::LabelledOutputOptions& o,
                          const json& extras, const std::string& part) {
    try {
      host::write_labelled_outputs(out, m, c, o, extras);
      ADD_FAILURE() << "expected an error mentioning " << part;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(out.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
    EXPECT_EQ(read_bytes(out / "mesh.ply"), ply);
    EXPECT_EQ(read_bytes(out / "mesh.glb"), glb);
    for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
  };
  expect_error(mesh, ClassSet::scannet20(), options, nullptr, "has 20 classes");
  engine::TriangleMesh plain = mesh;
  plain.class_count = 0;
  plain.class_confidences.clear();
  expect_error(plain, classes, options, nullptr, "--export-probs needs a mesh with class confidences");
  expect_error(mesh, classes, options, {{"classes", 1}}, "\"classes\"");
  expect_error(mesh, classes, options, json::array({1}), "must be a JSON object");
  // Refused by the glTF writer after the PLY was staged: the staged PLY goes too.
  expect_error(mesh, classes, options, {{"empty", json::object()}}, "empty object");
}

// The set file by file, as reconstruct writes it (timing mesh.ply apart):
// nothing is in place before commit(), a writer dropped before it leaves
// nothing, and the files are those of write_labelled_outputs.
TEST_F(LabelledExport, WriterPutsTheSetInPlaceOnCommitOnly) {
  const ClassSet classes = three_classes();
  const engine::TriangleMesh mesh = labelled_mesh(50, 60, classes, 20);
  host::LabelledOutputOptions options;
  options.export_probs = true;
  const fs::path out = dir_ / "out";
  {
    host::LabelledOutputWriter dropped(out, mesh, classes, options);
    dropped.write_ply();
    dropped.write_glb();
  }
  EXPECT_TRUE(fs::is_empty(out));
  host::LabelledOutputWriter writer(out, mesh, classes, options, {{"parameters", {{"frames", "all"}}}});
  writer.write_ply();
  writer.write_glb();
  writer.write_probabilities();
  EXPECT_FALSE(fs::exists(out / "mesh.ply"));
  const host::LabelledOutputFiles files = writer.commit();
  host::write_labelled_outputs(dir_ / "whole", mesh, classes, options, {{"parameters", {{"frames", "all"}}}});
  for (const fs::path& file : {files.ply, files.glb, files.probs, files.probs_table, files.reliability}) {
    EXPECT_EQ(read_bytes(file), read_bytes(dir_ / "whole" / file.filename())) << file;
  }
}

TEST_F(LabelledExport, PlainMeshIsWrittenExactlyAsBefore) {
  engine::TriangleMesh mesh = labelled_mesh(200, 300, three_classes(), 19);
  mesh.class_count = 0;
  mesh.class_confidences.clear();
  mesh.reliability.clear();
  const json extras = {{"parameters", {{"voxel_size", 0.02f}}}};
  host::write_ply(dir_ / "mesh.ply", mesh);
  host::write_glb(dir_ / "mesh.glb", mesh, extras);
  const host::LabelledOutputFiles files =
      host::write_labelled_outputs(dir_ / "out", mesh, ClassSet::scannet20(), {}, extras);
  EXPECT_EQ(read_bytes(files.ply), read_bytes(dir_ / "mesh.ply"));
  EXPECT_EQ(read_bytes(files.glb), read_bytes(dir_ / "mesh.glb"));
  EXPECT_TRUE(files.probs.empty());
  EXPECT_FALSE(fs::exists(dir_ / "out" / "mesh.probs.npy"));
}

}  // namespace
}  // namespace semfuse::test
