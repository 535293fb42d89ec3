// ScanNet ground truth: the NYU40 / ScanNet-20 tables, every writer read back
// by its reader, hand-written files in the shapes other tools produce, the
// PLY reader's columns and a file it cannot map, the aggregation + segs + tsv
// composition against a labels.ply, and one error naming the file for each
// kind of bad input. CPU only, milliseconds.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "host/scan/class_names.h"
#include "host/scan/ply_reader.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_annotations.h"
#include "host/scan/scannet_label_map.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using namespace semfuse::host;

// Folders made by fresh_dir, removed when the test binary exits normally (a
// crash leaves them for a look).
struct TempDirs {
  std::vector<fs::path> dirs;
  ~TempDirs() {
    std::error_code ec;
    for (const fs::path& d : dirs) fs::remove_all(d, ec);
  }
};

fs::path fresh_dir(const std::string& name) {
  static TempDirs made;
  fs::path dir = fs::temp_directory_path() / ("semfuse-test-gt-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  made.dirs.push_back(dir);
  return dir;
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Runs `f`, which must throw ScanError whose message names `file` and holds `what`.
void expect_scan_error(const std::function<void()>& f, const fs::path& file, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no error for " << file << " (expected '" << what << "')";
  } catch (const ScanError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file.string()), std::string::npos) << "message does not name the file: " << message;
    EXPECT_NE(message.find(what), std::string::npos) << "message lacks '" << what << "': " << message;
  }
}

template <typename T>
std::string raw(const T& v) {
  return std::string(reinterpret_cast<const char*>(&v), sizeof(T));
}

// Two quads side by side (6 vertices, 4 triangles) with distinct colours.
ScanNetMesh small_mesh() {
  ScanNetMesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0.5f};
  for (uint8_t v = 0; v < 6; ++v) {
    for (uint8_t c : {uint8_t(10 * v), uint8_t(10 * v + 1), uint8_t(10 * v + 2), uint8_t(200 + v)}) m.colors.push_back(c);
  }
  m.indices = {0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4};
  return m;
}

// Segments 7 (vertices 0, 3), 9 (1, 4), 2 (2), 5 (5): the wall is segment 7,
// the chair segments 9 and 2, segment 5 belongs to no object.
ScanNetSegmentation small_segs() {
  ScanNetSegmentation s = ScanNetSegmentation::for_scene("scene0007_00");
  s.seg_indices = {7, 9, 2, 7, 9, 5};
  return s;
}

ScanNetAggregation small_aggregation() {
  ScanNetAggregation a = ScanNetAggregation::for_scene("scene0007_00");
  a.seg_groups = {{0, 0, {7}, "wall"}, {1, 3, {9, 2}, "office chair"}};
  return a;
}

LabelMapEntry entry(uint32_t id, const std::string& raw_category, uint16_t nyu40id) {
  LabelMapEntry e;
  e.id = id;
  e.raw_category = raw_category;
  e.category = raw_category;
  e.count = 100 + id;
  e.nyu40id = nyu40id;
  return e;
}

ScanNetLabelMap small_label_map() {
  return ScanNetLabelMap({entry(1, "wall", 1), entry(2, "chair", 5), entry(40, "office chair", 5),
                          entry(15, "bookshelf", 10)});
}

// What the composition must give per vertex.
const std::vector<uint16_t> kExpectedLabels = {1, 5, 5, 1, 5, 0};
const std::vector<uint16_t> kExpectedInstances = {1, 4, 4, 1, 4, 0};

// A scan folder with every ground-truth file, labels.ply last so tests can drop it.
fs::path write_scan_folder(const std::string& name, bool with_labels_ply) {
  const fs::path dir = fresh_dir(name);
  const auto paths = scannet_ground_truth_paths(dir, "scene0007_00");
  write_scannet_mesh_ply(paths.mesh, small_mesh());
  write_scannet_segs_json(paths.segs, small_segs());
  write_scannet_aggregation_json(paths.aggregation, small_aggregation());
  write_scannet_label_map(paths.label_map, small_label_map());
  if (with_labels_ply) write_scannet_labels_ply(paths.labels_mesh, small_mesh(), kExpectedLabels);
  return dir;
}

// ---------------------------------------------------------------- class tables

TEST(ClassNames, Nyu40NamesAsScanNetSpellsThem) {
  EXPECT_EQ(nyu40_class_name(1), "wall");
  EXPECT_EQ(nyu40_class_name(20), "floor mat");
  EXPECT_EQ(nyu40_class_name(24), "refridgerator");
  EXPECT_EQ(nyu40_class_name(32), "night stand");
  EXPECT_EQ(nyu40_class_name(38), "otherstructure");
  EXPECT_EQ(nyu40_class_name(40), "otherprop");
  std::set<std::string_view> names;
  for (uint16_t id = 1; id <= kNyu40ClassCount; ++id) {
    names.insert(nyu40_class_name(id));
    EXPECT_EQ(nyu40_id_of(nyu40_class_name(id)), id);
  }
  EXPECT_EQ(names.size(), 40u);
  EXPECT_EQ(nyu40_id_of("refrigerator"), 24);
  EXPECT_FALSE(nyu40_id_of("couch"));
  EXPECT_FALSE(nyu40_id_of(""));
  EXPECT_THROW(nyu40_class_name(0), std::out_of_range);
  EXPECT_THROW(nyu40_class_name(41), std::out_of_range);
}

TEST(ClassNames, ScanNet20ClassesAndPalette) {
  const std::vector<uint16_t> ids = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39};
  const auto& classes = scannet20_classes();
  ASSERT_EQ(classes.size(), ids.size());
  std::set<std::tuple<int, int, int>> colours;
  for (size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(classes[i].nyu40_id, ids[i]);
    EXPECT_EQ(classes[i].color, nyu40_color(ids[i]));
    EXPECT_EQ(scannet20_index_of_nyu40(ids[i]), i);
    EXPECT_EQ(scannet20_index_of_name(classes[i].name), i);
    colours.insert({classes[i].color.r, classes[i].color.g, classes[i].color.b});
  }
  EXPECT_EQ(colours.size(), 20u);
  EXPECT_EQ(classes[14].name, "refrigerator");
  EXPECT_EQ(classes[19].name, "otherfurniture");
  EXPECT_EQ(scannet20_index_of_name("refridgerator"), 14u);
  EXPECT_FALSE(scannet20_index_of_nyu40(13));  // blinds
  EXPECT_FALSE(scannet20_index_of_nyu40(0));
  EXPECT_FALSE(scannet20_index_of_name("ceiling"));
  // Spot checks against ScanNet's create_color_palette.
  EXPECT_EQ(nyu40_color(0), (Rgb8{0, 0, 0}));
  EXPECT_EQ(nyu40_color(1), (Rgb8{174, 199, 232}));
  EXPECT_EQ(nyu40_color(5), (Rgb8{188, 189, 34}));
  EXPECT_EQ(nyu40_color(24), (Rgb8{255, 127, 14}));
  EXPECT_EQ(nyu40_color(28), (Rgb8{158, 218, 229}));
  EXPECT_EQ(nyu40_color(39), (Rgb8{82, 84, 163}));
  EXPECT_EQ(nyu40_color(40), (Rgb8{100, 85, 144}));
  EXPECT_THROW(nyu40_color(41), std::out_of_range);
}

// ---------------------------------------------------------------- round trips

TEST(ScanNetMeshPly, RoundTripsInScanNetsLayout) {
  const fs::path dir = fresh_dir("mesh");
  const ScanNetMesh m = small_mesh();
  write_scannet_mesh_ply(dir / "a_vh_clean_2.ply", m);
  EXPECT_FALSE(fs::exists(dir / "a_vh_clean_2.ply.partial"));
  const std::string bytes = read_bytes(dir / "a_vh_clean_2.ply");
  EXPECT_NE(bytes.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(bytes.find("property uchar alpha\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"),
            std::string::npos);
  const ScanNetMesh back = read_scannet_mesh_ply(dir / "a_vh_clean_2.ply");
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.colors, m.colors);
  EXPECT_EQ(back.indices, m.indices);
}

TEST(ScanNetMeshPly, MeshWithoutColoursIsWrittenGrey) {
  const fs::path dir = fresh_dir("grey");
  ScanNetMesh m = small_mesh();
  m.colors.clear();
  write_scannet_mesh_ply(dir / "m.ply", m);
  const ScanNetMesh back = read_scannet_mesh_ply(dir / "m.ply");
  ASSERT_EQ(back.colors.size(), 24u);
  EXPECT_EQ(back.colors[0], 200);
  EXPECT_EQ(back.colors[3], 255);
}

TEST(ScanNetLabelsPly, RoundTripsAndIsColouredByLabel) {
  const fs::path dir = fresh_dir("labels");
  write_scannet_labels_ply(dir / "l.ply", small_mesh(), kExpectedLabels);
  EXPECT_NE(read_bytes(dir / "l.ply").find("property uchar alpha\nproperty ushort label\n"), std::string::npos);
  const ScanNetLabeledMesh back = read_scannet_labels_ply(dir / "l.ply");
  EXPECT_EQ(back.labels, kExpectedLabels);
  EXPECT_EQ(back.mesh.positions, small_mesh().positions);
  EXPECT_EQ(back.mesh.indices, small_mesh().indices);
  for (size_t v = 0; v < kExpectedLabels.size(); ++v) {
    const Rgb8 c = nyu40_color(kExpectedLabels[v]);
    EXPECT_EQ(back.mesh.colors[4 * v + 0], c.r);
    EXPECT_EQ(back.mesh.colors[4 * v + 1], c.g);
    EXPECT_EQ(back.mesh.colors[4 * v + 2], c.b);
    EXPECT_EQ(back.mesh.colors[4 * v + 3], 255);
  }
  // A plain mesh reader reads a labels.ply too (the label is skipped).
  EXPECT_EQ(read_scannet_mesh_ply(dir / "l.ply").vertex_count(), 6u);
}

TEST(ScanNetSegsJson, RoundTrips) {
  const fs::path dir = fresh_dir("segs");
  const ScanNetSegmentation s = small_segs();
  write_scannet_segs_json(dir / "s.json", s);
  const std::string text = read_bytes(dir / "s.json");
  EXPECT_EQ(text.find("{\"params\":{\"kThresh\":\"0.0001\""), 0u);
  EXPECT_NE(text.find("\"sceneId\":\"scene0007_00_vh_clean_2\""), std::string::npos);
  const ScanNetSegmentation back = read_scannet_segs_json(dir / "s.json");
  EXPECT_EQ(back.scene_id, s.scene_id);
  EXPECT_EQ(back.params, s.params);
  EXPECT_EQ(back.seg_indices, s.seg_indices);
}

TEST(ScanNetAggregationJson, RoundTrips) {
  const fs::path dir = fresh_dir("agg");
  const ScanNetAggregation a = small_aggregation();
  write_scannet_aggregation_json(dir / "a.json", a);
  const ScanNetAggregation back = read_scannet_aggregation_json(dir / "a.json");
  EXPECT_EQ(back.scene_id, "scannet.scene0007_00");
  EXPECT_EQ(back.app_id, a.app_id);
  EXPECT_EQ(back.segments_file, "scannet.scene0007_00_vh_clean_2.0.010000.segs.json");
  ASSERT_EQ(back.seg_groups.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.seg_groups[i].id, a.seg_groups[i].id);
    EXPECT_EQ(back.seg_groups[i].object_id, a.seg_groups[i].object_id);
    EXPECT_EQ(back.seg_groups[i].segments, a.seg_groups[i].segments);
    EXPECT_EQ(back.seg_groups[i].label, a.seg_groups[i].label);
  }
}

TEST(ScanNetLabelMapTsv, RoundTripsWithScanNetsColumns) {
  const fs::path dir = fresh_dir("tsv");
  std::vector<LabelMapEntry> entries = {entry(1, "wall", 1), entry(40, "office chair", 5), entry(99, "\"odd\"", 0)};
  entries[0].other_columns = {{"mpcat40", "wall"}, {"mpcat40index", "1"}, {"my_extra", "x y"}};
  write_scannet_label_map(dir / "m.tsv", ScanNetLabelMap(entries));
  const std::string text = read_bytes(dir / "m.tsv");
  EXPECT_EQ(text.find("id\traw_category\tcategory\tcount\tnyu40id\teigen13id\tnyuClass\tnyu40class\t"), 0u);
  const ScanNetLabelMap back = read_scannet_label_map(dir / "m.tsv");
  ASSERT_EQ(back.entries().size(), 3u);
  EXPECT_EQ(back.entries()[1].nyu40class, "chair");  // filled from the nyu40 table
  EXPECT_EQ(back.entries()[2].raw_category, "\"odd\"");
  EXPECT_EQ(back.entries()[1].count, 140u);
  auto other = [&](size_t e, const std::string& column) {
    for (const auto& [name, value] : back.entries()[e].other_columns) {
      if (name == column) return value;
    }
    return std::string("<absent>");
  };
  EXPECT_EQ(other(0, "mpcat40index"), "1");
  EXPECT_EQ(other(0, "my_extra"), "x y");
  EXPECT_EQ(other(1, "my_extra"), "");
  EXPECT_EQ(back.nyu40_of_raw_category("office chair"), 5);
  EXPECT_EQ(back.nyu40_of_label_id(1), 1);
  EXPECT_FALSE(back.nyu40_of_label_id(2));
  EXPECT_FALSE(back.nyu40_of_raw_category("chair"));
}

TEST(ScanNetLabelMapTsv, FindsColumnsByName) {
  const fs::path dir = fresh_dir("tsv-order");
  // Reordered columns, an extra one, CRLF line ends, a quoted field, a short row.
  write_bytes(dir / "m.tsv",
              "nyu40id\tsynonyms\traw_category\tid\r\n"
              "5\tseat\tchair\t2\r\n"
              "1\t\"a\tb\"\twall\t1\r\n"
              "\r\n"
              "39\t\tcouch table\t7\r\n");
  const ScanNetLabelMap m = read_scannet_label_map(dir / "m.tsv");
  ASSERT_EQ(m.entries().size(), 3u);
  EXPECT_EQ(m.nyu40_of_raw_category("chair"), 5);
  EXPECT_EQ(m.nyu40_of_raw_category("wall"), 1);
  EXPECT_EQ(m.nyu40_of_label_id(7), 39);
  EXPECT_EQ(m.entries()[1].other_columns, (std::vector<std::pair<std::string, std::string>>{{"synonyms", "a\tb"}}));
}

TEST(ScanNetLabelMapTsv, MapsLabelImagesToNyu40) {
  const ScanNetLabelMap m = small_label_map();
  const std::vector<uint16_t> image = {0, 1, 2, 40, 15, 0, 1};
  EXPECT_EQ(label_image_to_nyu40(m, image, "label-filt/3.png"), (std::vector<uint16_t>{0, 1, 5, 5, 10, 0, 1}));
  const std::vector<uint16_t> bad = {1, 2, 3};
  expect_scan_error([&] { label_image_to_nyu40(m, bad, "label-filt/3.png"); }, "label-filt/3.png",
                    "label id 3 (pixel 2) is not in the label map");
}

// ---------------------------------------------------------------- other writers' files

TEST(ScanNetMeshPly, ReadsAHandWrittenAsciiPly) {
  const fs::path dir = fresh_dir("ascii");
  write_bytes(dir / "a.ply",
              "ply\r\n"
              "format ascii 1.0\r\n"
              "comment made by hand\r\n"
              "obj_info nothing\r\n"
              "element vertex 4\r\n"
              "property double x\r\nproperty double y\r\nproperty double z\r\n"
              "property float nx\r\nproperty float ny\r\nproperty float nz\r\n"
              "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
              "property list uchar float texcoords\r\n"
              "property int label\r\n"
              "element material 1\r\n"
              "property uchar ambient\r\n"
              "element face 2\r\n"
              "property uchar flags\r\n"
              "property list uchar uint vertex_index\r\n"
              "end_header\r\n"
              "0 0 0  0 0 1  255 0 0  2 0.5 0.5  1\r\n"
              "1.5 0 0  0 0 1  0 255 0  0  2\r\n"
              "1 2 -0.25  0 0 1  0 0 255  1 7  5\r\n"
              "+0 1e0 0  0 0 1  9 9 9  0  40\r\n"
              "12\r\n"
              "0 3 0 1 2\r\n"
              "1 3 0 2 3\r\n");
  const ScanNetLabeledMesh m = read_scannet_labels_ply(dir / "a.ply");
  EXPECT_EQ(m.mesh.positions, (std::vector<float>{0, 0, 0, 1.5f, 0, 0, 1, 2, -0.25f, 0, 1, 0}));
  EXPECT_EQ(m.mesh.colors,
            (std::vector<uint8_t>{255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 9, 9, 9, 255}));
  EXPECT_EQ(m.mesh.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(m.labels, (std::vector<uint16_t>{1, 2, 5, 40}));
}

TEST(ScanNetMeshPly, SkipsUnknownBinaryPropertiesByType) {
  const fs::path dir = fresh_dir("binary-extra");
  std::string b =
      "ply\nformat binary_little_endian 1.0\n"
      "element vertex 3\n"
      "property int16 flags\nproperty double x\nproperty double y\nproperty double z\n"
      "property list ushort int8 ring\n"
      "property uint8 red\nproperty uint8 green\nproperty uint8 blue\nproperty uint8 alpha\n"
      "property uint16 label\nproperty float64 quality\n"
      "element face 1\n"
      "property list int uint32 vertex_indices\nproperty float area\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
      "end_header\n";
  for (int v = 0; v < 3; ++v) {
    b += raw(int16_t(-v));
    for (double c : {double(v), 2.0 * v, -1.0}) b += raw(c);
    b += raw(uint16_t(v));  // ring of v items
    for (int k = 0; k < v; ++k) b += raw(int8_t(-k));
    for (uint8_t c : {uint8_t(v), uint8_t(2 * v), uint8_t(3 * v), uint8_t(128)}) b += raw(c);
    b += raw(uint16_t(33 + v));
    b += raw(0.5 * v);
  }
  b += raw(int32_t(3)) + raw(uint32_t(2)) + raw(uint32_t(1)) + raw(uint32_t(0)) + raw(1.25f);
  b += raw(int32_t(0)) + raw(int32_t(1));
  write_bytes(dir / "b.ply", b);
  const ScanNetLabeledMesh m = read_scannet_labels_ply(dir / "b.ply");
  EXPECT_EQ(m.mesh.positions, (std::vector<float>{0, 0, -1, 1, 2, -1, 2, 4, -1}));
  EXPECT_EQ(m.mesh.colors, (std::vector<uint8_t>{0, 0, 0, 128, 1, 2, 3, 128, 2, 4, 6, 128}));
  EXPECT_EQ(m.mesh.indices, (std::vector<uint32_t>{2, 1, 0}));
  EXPECT_EQ(m.labels, (std::vector<uint16_t>{33, 34, 35}));
}

TEST(ScanNetMeshPly, ReadsAPointCloudWithoutFacesOrColours) {
  const fs::path dir = fresh_dir("points");
  write_bytes(dir / "p.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                             "property float z\nend_header\n1 2 3\n4 5 6\n");
  const ScanNetMesh m = read_scannet_mesh_ply(dir / "p.ply");
  EXPECT_EQ(m.vertex_count(), 2u);
  EXPECT_TRUE(m.colors.empty());
  EXPECT_TRUE(m.indices.empty());
}

TEST(ScanNetMeshPly, SkipsAnElementWithoutPropertiesWhateverItsCount) {
  // Its records take no bytes, so its count says nothing about the file.
  const fs::path dir = fresh_dir("empty-element");
  write_bytes(dir / "e.ply", "ply\nformat binary_little_endian 1.0\nelement nothing 18446744073709551615\n"
                             "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n" +
                                 raw(1.0f) + raw(2.0f) + raw(3.0f));
  const ScanNetMesh m = read_scannet_mesh_ply(dir / "e.ply");
  EXPECT_EQ(m.positions, (std::vector<float>{1, 2, 3}));
}

// What the reader hands back: binary columns in the file's own types, ascii
// ones in double, where a token outside its declared type (300 in a uchar)
// is kept for the caller to judge; both read as double exactly.
TEST(PlyReader, BinaryColumnsKeepTheirTypesAsciiColumnsAreDouble) {
  const fs::path dir = fresh_dir("column-types");
  const std::string header =
      "element vertex 2\nproperty short s\nproperty uchar u\nproperty float f\nproperty double d\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  write_bytes(dir / "b.ply", "ply\nformat binary_little_endian 1.0\n" + header + raw(int16_t(-7)) + raw(uint8_t(200)) +
                                 raw(0.1f) + raw(1e300) + raw(int16_t(8)) + raw(uint8_t(1)) + raw(-2.5f) + raw(-0.25) +
                                 raw(uint8_t(3)) + raw(int32_t(1)) + raw(int32_t(-1)) + raw(int32_t(0)));
  write_bytes(dir / "a.ply", "ply\nformat ascii 1.0\n" + header + "-7 300 0.1 1e300\n8 1 -2.5 -0.25\n3 1 -1 0\n");
  const PlyRequest request = {{"vertex", {"s", "u", "f", "d"}}, {"face", {"vertex_indices"}}};

  const PlyContents binary = read_ply_contents(dir / "b.ply", request);
  const auto& columns = binary.scalars.at("vertex");
  ASSERT_EQ(columns.size(), 4u);
  EXPECT_EQ(columns.at("s").type(), PlyType::Int16);
  EXPECT_EQ(columns.at("u").type(), PlyType::UInt8);
  EXPECT_EQ(columns.at("f").type(), PlyType::Float32);
  EXPECT_EQ(columns.at("d").type(), PlyType::Float64);
  ASSERT_TRUE(columns.at("s").get_if<int16_t>());
  EXPECT_EQ(*columns.at("s").get_if<int16_t>(), (std::vector<int16_t>{-7, 8}));
  ASSERT_TRUE(columns.at("u").get_if<uint8_t>());
  EXPECT_EQ(*columns.at("u").get_if<uint8_t>(), (std::vector<uint8_t>{200, 1}));
  EXPECT_EQ(columns.at("u").get_if<double>(), nullptr);
  ASSERT_TRUE(columns.at("f").get_if<float>());
  EXPECT_EQ(*columns.at("f").get_if<float>(), (std::vector<float>{0.1f, -2.5f}));
  EXPECT_EQ(columns.at("f")[0], static_cast<double>(0.1f));
  EXPECT_EQ(columns.at("d")[0], 1e300);
  EXPECT_EQ(columns.at("d")[1], -0.25);
  EXPECT_EQ(columns.at("s")[0], -7.0);
  const PlyList& faces = binary.lists.at("face").at("vertex_indices");
  EXPECT_EQ(faces.offsets, (std::vector<size_t>{0, 3}));
  ASSERT_TRUE(faces.items.get_if<int32_t>());
  EXPECT_EQ(*faces.items.get_if<int32_t>(), (std::vector<int32_t>{1, -1, 0}));

  const PlyContents ascii = read_ply_contents(dir / "a.ply", request);
  const std::map<std::string, std::vector<double>> expected = {
      {"s", {-7, 8}}, {"u", {300, 1}}, {"f", {0.1, -2.5}}, {"d", {1e300, -0.25}}};
  for (const auto& [name, values] : expected) {
    SCOPED_TRACE(name);
    const PlyColumn& column = ascii.scalars.at("vertex").at(name);
    EXPECT_EQ(column.type(), PlyType::Float64);
    ASSERT_TRUE(column.get_if<double>());
    EXPECT_EQ(*column.get_if<double>(), values);
  }
  const PlyList& ascii_faces = ascii.lists.at("face").at("vertex_indices");
  EXPECT_EQ(ascii_faces.offsets, (std::vector<size_t>{0, 3}));
  ASSERT_TRUE(ascii_faces.items.get_if<double>());
  EXPECT_EQ(*ascii_faces.items.get_if<double>(), (std::vector<double>{1, -1, 0}));
}

TEST(PlyReader, ReadsAFileThatCannotBeMapped) {
  // A named pipe has no size to map: its bytes come through a stream.
  const fs::path dir = fresh_dir("pipe");
  const fs::path pipe = dir / "p.ply";
  ASSERT_EQ(::mkfifo(pipe.c_str(), 0600), 0);
  const std::string bytes =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n" +
      raw(1.0f) + raw(2.0f) + raw(3.0f);
  std::thread writer([&] { std::ofstream(pipe, std::ios::binary) << bytes; });
  ScanNetMesh m;
  try {
    m = read_scannet_mesh_ply(pipe);
  } catch (...) {
    std::ifstream release(pipe);  // the writer waits for a reader to open the pipe
    writer.join();
    throw;
  }
  writer.join();
  EXPECT_EQ(m.positions, (std::vector<float>{1, 2, 3}));
}

// ---------------------------------------------------------------- composition

TEST(ScanNetGroundTruth, CompositionGivesTheLabelsOfTheLabelsPly) {
  const fs::path dir = write_scan_folder("compose", true);
  const ScanNetGroundTruthFiles paths = scannet_ground_truth_paths(dir, "scene0007_00");
  const std::vector<uint16_t> from_ply = read_scannet_labels_ply(paths.labels_mesh).labels;

  const ScanNetGroundTruth with_ply = load_scannet_ground_truth(dir, "scene0007_00");
  EXPECT_EQ(with_ply.files.labels_mesh, paths.labels_mesh);
  EXPECT_EQ(with_ply.nyu40_labels, from_ply);

  fs::remove(paths.labels_mesh);
  const ScanNetGroundTruth composed = load_scannet_ground_truth(dir, "scene0007_00");
  EXPECT_TRUE(composed.files.labels_mesh.empty());
  EXPECT_EQ(composed.files.mesh, paths.mesh);
  EXPECT_EQ(composed.files.segs, paths.segs);
  EXPECT_EQ(composed.files.aggregation, paths.aggregation);
  EXPECT_EQ(composed.files.label_map, paths.label_map);
  EXPECT_EQ(composed.nyu40_labels, from_ply);
  EXPECT_EQ(composed.nyu40_labels, kExpectedLabels);
  EXPECT_EQ(composed.instances, kExpectedInstances);
  EXPECT_EQ(composed.segments, small_segs().seg_indices);
  EXPECT_EQ(composed.mesh.indices, small_mesh().indices);
  EXPECT_EQ(with_ply.instances, composed.instances);
}

TEST(ScanNetGroundTruth, FindsTheDataSetsLabelMapTwoLevelsUp) {
  const fs::path root = write_scan_folder("layout", false);
  const fs::path scan = root / "scans" / "scene0007_00";
  fs::create_directories(scan);
  for (const char* f : {"scene0007_00_vh_clean_2.ply", "scene0007_00_vh_clean_2.0.010000.segs.json",
                        "scene0007_00.aggregation.json"}) {
    fs::rename(root / f, scan / f);
  }
  const ScanNetGroundTruth gt = load_scannet_ground_truth(scan.string() + "/", "scene0007_00");
  EXPECT_EQ(fs::canonical(gt.files.label_map), fs::canonical(root / kScanNetLabelMapName));
  EXPECT_EQ(gt.nyu40_labels, kExpectedLabels);
}

TEST(ScanNetGroundTruth, LabelsPlyAloneGivesMeshAndLabels) {
  const fs::path dir = fresh_dir("labels-only");
  write_scannet_labels_ply(dir / "s_vh_clean_2.labels.ply", small_mesh(), kExpectedLabels);
  const ScanNetGroundTruth gt = load_scannet_ground_truth(dir, "s");
  EXPECT_TRUE(gt.files.mesh.empty());
  EXPECT_EQ(gt.mesh.vertex_count(), 6u);
  EXPECT_EQ(gt.nyu40_labels, kExpectedLabels);
  EXPECT_TRUE(gt.instances.empty());
  EXPECT_TRUE(gt.segments.empty());
}

TEST(ScanNetGroundTruth, WithoutALabelMapGivesInstancesOnly) {
  const fs::path dir = write_scan_folder("no-map", false);
  fs::remove(dir / kScanNetLabelMapName);
  const ScanNetGroundTruth gt = load_scannet_ground_truth(dir, "scene0007_00");
  EXPECT_TRUE(gt.files.label_map.empty());
  EXPECT_TRUE(gt.nyu40_labels.empty());
  EXPECT_EQ(gt.instances, kExpectedInstances);
}

// ---------------------------------------------------------------- bad input

TEST(ScanNetBadInput, PlyFiles) {
  const fs::path dir = fresh_dir("bad-ply");
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\nproperty ushort label\nelement face 1\n"
                           "property list uchar int vertex_indices\nend_header\n";
  const std::string verts = "0 0 0 1\n1 0 0 2\n0 1 0 3\n";
  struct Case {
    std::string name, bytes, what;
  };
  write_scannet_mesh_ply(dir / "whole.ply", small_mesh());
  const std::string binary = read_bytes(dir / "whole.ply");
  const size_t header_end = binary.find("end_header\n") + 11;
  const std::vector<Case> cases = {
      {"empty.ply", "", "not a PLY file"},
      {"magic.ply", "PLY\nformat ascii 1.0\nend_header\n", "not a PLY file"},
      {"no-end.ply", "ply\nformat ascii 1.0\nelement vertex 0\n", "bad PLY header: no end_header"},
      {"no-format.ply", "ply\nelement vertex 0\nend_header\n", "bad PLY header: no format line"},
      {"format.ply", "ply\nformat binary 1.0\nend_header\n", "unknown format"},
      {"version.ply", "ply\nformat ascii 2.0\nend_header\n", "unknown version"},
      {"big-endian.ply", "ply\nformat binary_big_endian 1.0\nend_header\n", "binary_big_endian PLY is not supported"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\nend_header\n",
       "unknown property type 'float16'"},
      {"orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n", "property before any element"},
      {"count.ply", "ply\nformat ascii 1.0\nelement vertex many\nend_header\n", "expected 'element NAME COUNT'"},
      {"keyword.ply", "ply\nformat ascii 1.0\nvertices 3\nend_header\n", "unknown keyword 'vertices'"},
      {"float-count.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
       "a list count must have an integer type"},
      {"no-vertex.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n", "no vertex element"},
      {"no-z.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
       "vertices need properties x, y and z"},
      {"no-face-list.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                           "property float z\nproperty ushort label\nelement face 1\nproperty uchar n\nend_header\n1 2 3 0\n3\n",
       "faces need a list property vertex_indices"},
      {"short-ascii.ply", head + "0 0 0 1\n1 0 0 2\n", "truncated PLY: the data ends in vertex 2 of 3"},
      {"short-faces.ply", head + verts + "3 0 1\n", "truncated PLY: the data ends in face 0 of 1"},
      {"nan-token.ply", head + "0 0 0 1\n1 zero 0 2\n0 1 0 3\n3 0 1 2\n", "vertex 1 of 3: 'zero' is not a number"},
      {"index.ply", head + verts + "3 0 1 3\n", "face 0: vertex index 3 out of range (the mesh has 3 vertices)"},
      {"negative-index.ply", head + verts + "3 0 -1 2\n", "face 0: vertex index -1 out of range"},
      {"quad.ply", head + verts + "4 0 1 2 0\n", "face 0 has 4 vertices; only triangles are supported"},
      {"fraction.ply", head + verts + "3 0 1.5 2\n", "list 'vertex_indices' item 1.5 is not an integer"},
      {"list-count.ply", head + verts + "-3 0 1 2\n", "list 'vertex_indices' has a bad item count"},
      {"label.ply", head + "0 0 0 1\n1 0 0 41\n0 1 0 3\n3 0 1 2\n", "vertex 1: label 41 is not an nyu40 id"},
      {"colour.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                     "property int red\nproperty int green\nproperty int blue\nproperty ushort label\nend_header\n"
                     "0 0 0 300 0 0 1\n",
       "vertex 0: red 300 is not a colour value 0..255"},
      {"no-label.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                       "property float z\nend_header\n0 0 0\n",
       "no vertex property 'label'"},
      {"binary-vertices.ply", binary.substr(0, header_end + 50), "truncated PLY: the data ends in vertex 3 of 6"},
      {"binary-faces.ply", binary.substr(0, binary.size() - 5), "truncated PLY: the data ends in face 3 of 4"},
      {"lying-count.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 99999999999\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n" + std::string(24, '\0'),
       "truncated PLY: the data ends in vertex 2 of 99999999999"},
      {"lying-face-count.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
       "property float z\nelement face 6148914691236517206\nproperty list uchar int vertex_indices\nend_header\n" +
           std::string(3, '\0'),
       "truncated PLY: the data ends in face 3 of 6148914691236517206"},
      {"twice.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float x\n"
                    "end_header\n",
       "line 6 'property float x': property 'x' declared twice"},
      {"element-twice.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                            "property float z\nproperty ushort label\nelement vertex 1\nproperty float x\nend_header\n"
                            "0 0 0 1\n1 0 0 2\n5\n",
       "line 8 'element vertex 1': element 'vertex' declared twice"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    write_bytes(dir / c.name, c.bytes);
    expect_scan_error([&] { read_scannet_labels_ply(dir / c.name); }, dir / c.name, c.what);
  }
  expect_scan_error([&] { read_scannet_mesh_ply(dir / "absent.ply"); }, dir / "absent.ply", "cannot open");
  fs::create_directories(dir / "folder.ply");
  expect_scan_error([&] { read_scannet_mesh_ply(dir / "folder.ply"); }, dir / "folder.ply", "is a folder");
}

TEST(ScanNetBadInput, JsonFiles) {
  const fs::path dir = fresh_dir("bad-json");
  struct Case {
    std::string name, text, what;
    bool aggregation;
  };
  const std::vector<Case> cases = {
      {"s-malformed.json", "{\"segIndices\": [1, 2,", "malformed JSON", false},
      {"s-array.json", "[1, 2]", "expected a JSON object", false},
      {"s-missing.json", "{\"sceneId\": \"x\"}", "no \"segIndices\"", false},
      {"s-type.json", "{\"segIndices\": 3}", "\"segIndices\" is not an array", false},
      {"s-negative.json", "{\"segIndices\": [0, -4]}", "segIndices[1] is -4, expected a whole number", false},
      {"s-fraction.json", "{\"segIndices\": [0.5]}", "segIndices[0] is 0.5", false},
      {"s-scene.json", "{\"sceneId\": 7, \"segIndices\": []}", "\"sceneId\" is 7, expected a string", false},
      {"s-params.json", "{\"params\": 1, \"segIndices\": []}", "\"params\" is not an object", false},
      {"s-overflow.json", "{\"segIndices\": [1e999]}", "malformed JSON: number overflow parsing '1e999'", false},
      {"a-overflow.json", "{\"segGroups\": [], \"appId\": -1e400}", "malformed JSON: number overflow", true},
      {"a-malformed.json", "{\"segGroups\": [}", "malformed JSON", true},
      {"a-missing.json", "{\"sceneId\": \"scannet.x\"}", "no \"segGroups\"", true},
      {"a-group.json", "{\"segGroups\": [3]}", "segGroups[0] is not an object", true},
      {"a-object.json", "{\"segGroups\": [{\"segments\": [], \"label\": \"wall\"}]}", "segGroups[0]: no \"objectId\"",
       true},
      {"a-object-type.json", "{\"segGroups\": [{\"objectId\": \"1\", \"segments\": [], \"label\": \"wall\"}]}",
       "segGroups[0].objectId is \"1\"", true},
      {"a-label.json", "{\"segGroups\": [{\"objectId\": 1, \"segments\": []}]}", "segGroups[0]: no \"label\"", true},
      {"a-segments.json", "{\"segGroups\": [{\"objectId\": 1, \"segments\": [1, \"x\"], \"label\": \"wall\"}]}",
       "segGroups[0].segments[1] is \"x\"", true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    write_bytes(dir / c.name, c.text);
    if (c.aggregation) {
      expect_scan_error([&] { read_scannet_aggregation_json(dir / c.name); }, dir / c.name, c.what);
    } else {
      expect_scan_error([&] { read_scannet_segs_json(dir / c.name); }, dir / c.name, c.what);
    }
  }
}

TEST(ScanNetBadInput, LabelMapFiles) {
  const fs::path dir = fresh_dir("bad-tsv");
  const std::string header = "id\traw_category\tnyu40id\n";
  struct Case {
    std::string name, text, what;
  };
  const std::vector<Case> cases = {
      {"empty.tsv", "", "no tab-separated header line"},
      {"no-nyu40.tsv", "id\traw_category\tcategory\n1\twall\twall\n", "missing column 'nyu40id'"},
      {"no-raw.tsv", "id\tnyu40id\n1\t1\n", "missing column 'raw_category'"},
      {"twice.tsv", "id\tid\traw_category\tnyu40id\n", "names column 'id' twice"},
      {"number.tsv", header + "1\twall\tone\n", "line 2: column 'nyu40id' holds 'one'"},
      {"empty-id.tsv", header + "\twall\t1\n", "line 2: column 'id' holds ''"},
      {"range.tsv", header + "1\twall\t41\n", "line 2: column 'nyu40id' holds '41', expected a whole number 0..40"},
      {"duplicate.tsv", header + "1\twall\t1\n1\tfloor\t2\n", "line 3: id 1 appears twice"},
      {"conflict.tsv", header + "1\twall\t1\n2\twall\t2\n", "line 3: raw category 'wall' maps to nyu40id 1 and 2"},
      {"wide.tsv", header + "1\twall\t1\textra\n", "line 2: 4 fields, but the header has 3 columns"},
      {"quote.tsv", header + "1\t\"wall\t1\n", "line 2: unterminated quote"},
      {"count.tsv", "id\traw_category\tnyu40id\tcount\n1\twall\t1\tlots\n", "column 'count' holds 'lots'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    write_bytes(dir / c.name, c.text);
    expect_scan_error([&] { read_scannet_label_map(dir / c.name); }, dir / c.name, c.what);
  }
}

TEST(ScanNetBadInput, DisagreeingScanFolders) {
  const std::string scene = "scene0007_00";
  {  // segs.json for another mesh
    const fs::path dir = write_scan_folder("segs-count", false);
    ScanNetSegmentation s = small_segs();
    s.seg_indices.push_back(5);
    write_scannet_segs_json(dir / (scene + "_vh_clean_2.0.010000.segs.json"), s);
    expect_scan_error([&] { load_scannet_ground_truth(dir, scene); }, dir / (scene + "_vh_clean_2.0.010000.segs.json"),
                      "7 segIndices, but the mesh has 6 vertices");
  }
  {  // one segment claimed by two objects: the later one gets it, as in ScanNet's scripts
    const ScanNetAggregation base = small_aggregation();
    ScanNetAggregation a = base;
    a.seg_groups[1].segments.push_back(7);
    const ScanNetSegmentation segs = small_segs();
    const VertexAnnotations plain = compose_vertex_annotations(base, segs, nullptr);
    const VertexAnnotations shared = compose_vertex_annotations(a, segs, nullptr);
    EXPECT_EQ(plain.shared_segments, 0u);
    EXPECT_EQ(shared.shared_segments, 1u);
    for (size_t v = 0; v < segs.seg_indices.size(); ++v) {
      if (segs.seg_indices[v] == 7) {
        EXPECT_EQ(shared.instances[v], a.seg_groups[1].object_id + 1) << "vertex " << v;
      } else {
        EXPECT_EQ(shared.instances[v], plain.instances[v]) << "vertex " << v;
      }
    }
  }
  {  // a label the map lacks, even when labels.ply supplies the labels
    const fs::path dir = write_scan_folder("unknown-label", true);
    ScanNetAggregation a = small_aggregation();
    a.seg_groups[0].label = "wal";
    write_scannet_aggregation_json(dir / (scene + ".aggregation.json"), a);
    expect_scan_error([&] { load_scannet_ground_truth(dir, scene); }, dir / (scene + ".aggregation.json"),
                      "label \"wal\" is not a raw_category of " + (dir / kScanNetLabelMapName).string());
  }
  {  // a segment the segmentation does not have
    const fs::path dir = write_scan_folder("unknown-segment", false);
    ScanNetAggregation a = small_aggregation();
    a.seg_groups[0].segments.push_back(11);
    write_scannet_aggregation_json(dir / (scene + ".aggregation.json"), a);
    expect_scan_error([&] { load_scannet_ground_truth(dir, scene); }, dir / (scene + ".aggregation.json"),
                      "segment 11 is not in " + (dir / (scene + "_vh_clean_2.0.010000.segs.json")).string());
  }
  {  // an aggregation without its segmentation
    const fs::path dir = write_scan_folder("no-segs", false);
    fs::remove(dir / (scene + "_vh_clean_2.0.010000.segs.json"));
    expect_scan_error([&] { load_scannet_ground_truth(dir, scene); }, dir / (scene + ".aggregation.json"),
                      "its segmentation scene0007_00_vh_clean_2.0.010000.segs.json is missing");
  }
  {  // labels.ply of another mesh
    const fs::path dir = write_scan_folder("labels-count", false);
    ScanNetMesh other = small_mesh();
    other.positions.resize(15);
    other.colors.resize(20);
    other.indices.resize(6);
    write_scannet_labels_ply(dir / (scene + "_vh_clean_2.labels.ply"), other, std::vector<uint16_t>(5, 1));
    expect_scan_error([&] { load_scannet_ground_truth(dir, scene); }, dir / (scene + "_vh_clean_2.labels.ply"),
                      "disagree: 5 vs 6 vertices");
    other = small_mesh();
    other.positions[7] += 0.01f;
    write_scannet_labels_ply(dir / (scene + "_vh_clean_2.labels.ply"), other, kExpectedLabels);
    expect_scan_error([&] { load_scannet_ground_truth(dir, scene); }, dir / (scene + "_vh_clean_2.labels.ply"),
                      "disagree: vertex 2 is at a different position");
  }
  {  // no mesh at all
    const fs::path dir = fresh_dir("no-mesh");
    expect_scan_error([&] { load_scannet_ground_truth(dir, scene); }, dir, "no ground-truth mesh");
  }
}

TEST(ScanNetBadInput, WritersRejectDataScanNetCouldNotRead) {
  const fs::path dir = fresh_dir("bad-writes");
  const ScanNetMesh m = small_mesh();
  EXPECT_THROW(write_scannet_labels_ply(dir / "l.ply", m, std::vector<uint16_t>(5, 1)), std::invalid_argument);
  EXPECT_THROW(write_scannet_labels_ply(dir / "l.ply", m, std::vector<uint16_t>(6, 41)), std::invalid_argument);
  ScanNetMesh broken = m;
  broken.indices[4] = 6;
  EXPECT_THROW(write_scannet_mesh_ply(dir / "m.ply", broken), std::invalid_argument);
  broken = m;
  broken.colors.resize(18);
  EXPECT_THROW(write_scannet_mesh_ply(dir / "m.ply", broken), std::invalid_argument);
  LabelMapEntry tab = entry(1, "wall\tfloor", 1);
  EXPECT_THROW(write_scannet_label_map(dir / "m.tsv", ScanNetLabelMap({tab})), std::invalid_argument);
  EXPECT_THROW(ScanNetLabelMap({entry(1, "wall", 1), entry(1, "floor", 2)}), std::invalid_argument);
  EXPECT_THROW(ScanNetLabelMap({entry(1, "wall", 41)}), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "l.ply") || fs::exists(dir / "m.ply") || fs::exists(dir / "m.tsv"));
  for (const auto& e : fs::directory_iterator(dir)) ADD_FAILURE() << "left behind: " << e.path();
}

}  // namespace
}  // namespace semfuse::test
