#include "host/scan/scannet_annotations.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "host/runtime/atomic_file.h"
#include "host/scan/class_names.h"
#include "host/scan/ply_reader.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

namespace fs = std::filesystem;
// Keys in file order, so params and files read and write like ScanNet's.
using Json = nlohmann::ordered_json;

// ---------------------------------------------------------------- PLY

bool whole_in_range(double v, double lo, double hi) { return v >= lo && v <= hi && v == std::floor(v); }

// A decoded PLY value as the file would spell it ("41", not "41.000000").
std::string number_text(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

const PlyColumn* column(const PlyContents& c, const std::string& element, const std::string& property) {
  const auto e = c.scalars.find(element);
  if (e == c.scalars.end()) return nullptr;
  const auto p = e->second.find(property);
  return p == e->second.end() ? nullptr : &p->second;
}

// Reads the mesh part of either PLY; `labels` (when not null) receives the
// `label` property, which must then exist.
ScanNetMesh read_mesh(const fs::path& path, std::vector<uint16_t>* labels) {
  const PlyContents c = read_ply_contents(
      path, {{"vertex", {"x", "y", "z", "red", "green", "blue", "alpha", "label"}},
             {"face", {"vertex_indices", "vertex_index"}}});
  const std::string file = path.string();
  const PlyElement* vertex = c.header.find("vertex");
  if (!vertex) throw ScanError(file + ": bad PLY header: no vertex element");
  const size_t nv = vertex->count;

  ScanNetMesh mesh;
  const auto *x = column(c, "vertex", "x"), *y = column(c, "vertex", "y"), *z = column(c, "vertex", "z");
  // (A list named x is not a scalar column, so it lands here too.)
  if (!x || !y || !z) throw ScanError(file + ": bad PLY header: vertices need properties x, y and z");
  mesh.positions.resize(3 * nv);
  for (size_t v = 0; v < nv; ++v) {
    mesh.positions[3 * v + 0] = static_cast<float>((*x)[v]);
    mesh.positions[3 * v + 1] = static_cast<float>((*y)[v]);
    mesh.positions[3 * v + 2] = static_cast<float>((*z)[v]);
  }

  const auto *r = column(c, "vertex", "red"), *g = column(c, "vertex", "green"), *b = column(c, "vertex", "blue");
  const auto* a = column(c, "vertex", "alpha");
  if (r && g && b) {
    mesh.colors.resize(4 * nv);
    const PlyColumn* channels[4] = {r, g, b, a};
    const char* names[4] = {"red", "green", "blue", "alpha"};
    for (size_t v = 0; v < nv; ++v) {
      for (int k = 0; k < 4; ++k) {
        double value = channels[k] ? (*channels[k])[v] : 255.0;
        if (!whole_in_range(value, 0, 255)) {
          throw ScanError(file + ": vertex " + std::to_string(v) + ": " + names[k] + " " + number_text(value) +
                          " is not a colour value 0..255");
        }
        mesh.colors[4 * v + k] = static_cast<uint8_t>(value);
      }
    }
  }

  if (labels) {
    const auto* l = column(c, "vertex", "label");
    if (!l) throw ScanError(file + ": no vertex property 'label' (the nyu40 id of each vertex)");
    labels->resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      if (!whole_in_range((*l)[v], 0, kNyu40ClassCount)) {
        throw ScanError(file + ": vertex " + std::to_string(v) + ": label " + number_text((*l)[v]) +
                        " is not an nyu40 id 0..40");
      }
      (*labels)[v] = static_cast<uint16_t>((*l)[v]);
    }
  }

  if (const PlyElement* face = c.header.find("face")) {
    const auto lists = c.lists.find("face");
    const PlyList* list = nullptr;
    if (lists != c.lists.end()) {
      for (const char* name : {"vertex_indices", "vertex_index"}) {
        if (lists->second.count(name)) list = &lists->second.at(name);
      }
    }
    if (!list) {
      throw ScanError(file + ": bad PLY header: faces need a list property vertex_indices (or vertex_index)");
    }
    mesh.indices.resize(3 * face->count);
    for (size_t f = 0; f < face->count; ++f) {
      const size_t n = list->offsets[f + 1] - list->offsets[f];
      if (n != 3) {
        throw ScanError(file + ": face " + std::to_string(f) + " has " + std::to_string(n) +
                        " vertices; only triangles are supported");
      }
      for (size_t k = 0; k < 3; ++k) {
        const double i = list->items[list->offsets[f] + k];
        if (!whole_in_range(i, 0, static_cast<double>(nv) - 1)) {
          throw ScanError(file + ": face " + std::to_string(f) + ": vertex index " + number_text(i) +
                          " out of range (the mesh has " + std::to_string(nv) + " vertices)");
        }
        mesh.indices[3 * f + k] = static_cast<uint32_t>(i);
      }
    }
  }
  return mesh;
}

void check_mesh(const fs::path& path, const ScanNetMesh& mesh) {
  const std::string file = path.string();
  if (mesh.positions.size() % 3) throw std::invalid_argument(file + ": positions are not 3 per vertex");
  if (mesh.indices.size() % 3) throw std::invalid_argument(file + ": indices are not 3 per triangle");
  const size_t nv = mesh.vertex_count();
  if (!mesh.colors.empty() && mesh.colors.size() != 4 * nv) {
    throw std::invalid_argument(file + ": colours are not 4 (RGBA) per vertex");
  }
  // ScanNet's face layout stores indices as int.
  if (nv > static_cast<size_t>(std::numeric_limits<int32_t>::max())) {
    throw std::invalid_argument(file + ": too many vertices for int indices");
  }
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= nv) {
      throw std::invalid_argument(file + ": triangle " + std::to_string(i / 3) + " names vertex " +
                                  std::to_string(mesh.indices[i]) + " of " + std::to_string(nv));
    }
  }
}

// Writes ScanNet's layout; `labels` (when not null) adds `ushort label` and
// colours each vertex by it.
void write_mesh(const fs::path& path, const ScanNetMesh& mesh, const uint16_t* labels) {
  check_mesh(path, mesh);
  const size_t nv = mesh.vertex_count(), nf = mesh.triangle_count();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by semfuse\n"
         << "element vertex " << nv << "\n"
         << "property float x\nproperty float y\nproperty float z\n"
         << "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n";
  if (labels) header << "property ushort label\n";
  header << "element face " << nf << "\n"
         << "property list uchar int vertex_indices\nend_header\n";

  const size_t vertex_bytes = 3 * sizeof(float) + 4 + (labels ? sizeof(uint16_t) : 0);
  constexpr size_t kFaceBytes = 1 + 3 * sizeof(int32_t);
  std::string data = header.str();
  const size_t vertex_start = data.size();
  data.resize(vertex_start + nv * vertex_bytes + nf * kFaceBytes);
  for (size_t v = 0; v < nv; ++v) {
    char* p = &data[vertex_start + v * vertex_bytes];
    std::memcpy(p, &mesh.positions[3 * v], 3 * sizeof(float));
    uint8_t rgba[4] = {200, 200, 200, 255};
    if (labels) {
      const Rgb8 c = nyu40_color(labels[v]);
      rgba[0] = c.r, rgba[1] = c.g, rgba[2] = c.b;
    } else if (!mesh.colors.empty()) {
      std::memcpy(rgba, &mesh.colors[4 * v], 4);
    }
    std::memcpy(p + 12, rgba, 4);
    if (labels) std::memcpy(p + 16, &labels[v], sizeof(uint16_t));
  }
  const size_t face_start = vertex_start + nv * vertex_bytes;
  for (size_t f = 0; f < nf; ++f) {
    char* p = &data[face_start + f * kFaceBytes];
    p[0] = 3;
    for (int k = 0; k < 3; ++k) {
      const int32_t i = static_cast<int32_t>(mesh.indices[3 * f + k]);
      std::memcpy(p + 1 + 4 * k, &i, sizeof(i));
    }
  }
  write_file_atomically(path, data);
}

// ---------------------------------------------------------------- JSON

Json read_json(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScanError(path.string() + ": cannot open");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    // A parse error, or a number too large for a double (out_of_range):
    // the message after the library's tag says what, a parse error's where.
    std::string what = e.what();
    const size_t tag = what.find("] ");
    if (tag != std::string::npos) what = what.substr(tag + 2);
    throw ScanError(path.string() + ": malformed JSON: " + what);
  }
}

uint32_t json_index(const Json& j, const std::string& where) {
  if (!j.is_number_unsigned() || j.get<uint64_t>() > std::numeric_limits<uint32_t>::max()) {
    throw ScanError(where + " is " + j.dump() + ", expected a whole number 0.." +
                    std::to_string(std::numeric_limits<uint32_t>::max()));
  }
  return j.get<uint32_t>();
}

std::string json_string(const Json& object, const char* key, const std::string& where, bool required) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) throw ScanError(where + ": no \"" + key + "\"");
    return {};
  }
  if (!it->is_string()) throw ScanError(where + ": \"" + key + "\" is " + it->dump() + ", expected a string");
  return it->get<std::string>();
}

const Json& json_array(const Json& object, const char* key, const std::string& where) {
  const auto it = object.find(key);
  if (it == object.end()) throw ScanError(where + ": no \"" + key + "\"");
  if (!it->is_array()) throw ScanError(where + ": \"" + key + "\" is not an array");
  return *it;
}

std::vector<uint32_t> json_indices(const Json& array, const std::string& where) {
  std::vector<uint32_t> out;
  out.reserve(array.size());
  for (size_t i = 0; i < array.size(); ++i) out.push_back(json_index(array[i], where + "[" + std::to_string(i) + "]"));
  return out;
}

fs::path normalised_dir(const fs::path& dir) {
  fs::path d = fs::absolute(dir).lexically_normal();
  if (d.filename().empty()) d = d.parent_path();
  return d;
}

}  // namespace

// ---------------------------------------------------------------- meshes

ScanNetMesh read_scannet_mesh_ply(const fs::path& path) { return read_mesh(path, nullptr); }

ScanNetLabeledMesh read_scannet_labels_ply(const fs::path& path) {
  ScanNetLabeledMesh out;
  out.mesh = read_mesh(path, &out.labels);
  return out;
}

void write_scannet_mesh_ply(const fs::path& path, const ScanNetMesh& mesh) { write_mesh(path, mesh, nullptr); }

void write_scannet_labels_ply(const fs::path& path, const ScanNetMesh& mesh, std::span<const uint16_t> nyu40_labels) {
  if (nyu40_labels.size() != mesh.vertex_count()) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(nyu40_labels.size()) + " labels for " +
                                std::to_string(mesh.vertex_count()) + " vertices");
  }
  for (size_t v = 0; v < nyu40_labels.size(); ++v) {
    if (nyu40_labels[v] > kNyu40ClassCount) {
      throw std::invalid_argument(path.string() + ": vertex " + std::to_string(v) + " has label " +
                                  std::to_string(nyu40_labels[v]) + ", not an nyu40 id 0..40");
    }
  }
  write_mesh(path, mesh, nyu40_labels.data());
}

// ---------------------------------------------------------------- segs.json

ScanNetSegmentation ScanNetSegmentation::for_scene(const std::string& scene) {
  ScanNetSegmentation s;
  s.scene_id = scene + "_vh_clean_2";
  // The values ScanNet's data documentation shows; its scripts never read them.
  s.params = {{"kThresh", "0.0001"},   {"segMinVerts", "20"},   {"minPoints", "750"},  {"maxPoints", "30000"},
              {"thinThresh", "0.05"},  {"flatThresh", "0.001"}, {"minLength", "0.02"}, {"maxLength", "1"}};
  return s;
}

ScanNetSegmentation read_scannet_segs_json(const fs::path& path) {
  const Json j = read_json(path);
  const std::string file = path.string();
  if (!j.is_object()) throw ScanError(file + ": expected a JSON object with \"segIndices\"");
  ScanNetSegmentation s;
  s.scene_id = json_string(j, "sceneId", file, false);
  if (const auto p = j.find("params"); p != j.end()) {
    if (!p->is_object()) throw ScanError(file + ": \"params\" is not an object");
    for (const auto& [key, value] : p->items()) {
      s.params.emplace_back(key, value.is_string() ? value.get<std::string>() : value.dump());
    }
  }
  s.seg_indices = json_indices(json_array(j, "segIndices", file), file + ": segIndices");
  return s;
}

void write_scannet_segs_json(const fs::path& path, const ScanNetSegmentation& segs) {
  Json j;
  Json params = Json::object();
  for (const auto& [key, value] : segs.params) params[key] = value;
  j["params"] = std::move(params);
  j["sceneId"] = segs.scene_id;
  j["segIndices"] = segs.seg_indices;
  write_file_atomically(path, j.dump() + "\n");
}

// ---------------------------------------------------------------- aggregation.json

ScanNetAggregation ScanNetAggregation::for_scene(const std::string& scene) {
  ScanNetAggregation a;
  a.scene_id = "scannet." + scene;
  a.app_id = "semfuse";
  a.segments_file = "scannet." + scene + "_vh_clean_2.0.010000.segs.json";
  return a;
}

ScanNetAggregation read_scannet_aggregation_json(const fs::path& path) {
  const Json j = read_json(path);
  const std::string file = path.string();
  if (!j.is_object()) throw ScanError(file + ": expected a JSON object with \"segGroups\"");
  ScanNetAggregation a;
  a.scene_id = json_string(j, "sceneId", file, false);
  a.app_id = json_string(j, "appId", file, false);
  a.segments_file = json_string(j, "segmentsFile", file, false);
  const Json& groups = json_array(j, "segGroups", file);
  for (size_t i = 0; i < groups.size(); ++i) {
    const std::string where = file + ": segGroups[" + std::to_string(i) + "]";
    const Json& g = groups[i];
    if (!g.is_object()) throw ScanError(where + " is not an object");
    ScanNetSegGroup group;
    group.id = g.contains("id") ? json_index(g["id"], where + ".id") : static_cast<uint32_t>(i);
    if (!g.contains("objectId")) throw ScanError(where + ": no \"objectId\"");
    group.object_id = json_index(g["objectId"], where + ".objectId");
    group.label = json_string(g, "label", where, true);
    group.segments = json_indices(json_array(g, "segments", where), where + ".segments");
    a.seg_groups.push_back(std::move(group));
  }
  return a;
}

void write_scannet_aggregation_json(const fs::path& path, const ScanNetAggregation& aggregation) {
  Json j;
  j["sceneId"] = aggregation.scene_id;
  j["appId"] = aggregation.app_id;
  Json groups = Json::array();
  for (const ScanNetSegGroup& g : aggregation.seg_groups) {
    Json group;
    group["id"] = g.id;
    group["objectId"] = g.object_id;
    group["segments"] = g.segments;
    group["label"] = g.label;
    groups.push_back(std::move(group));
  }
  j["segGroups"] = std::move(groups);
  j["segmentsFile"] = aggregation.segments_file;
  write_file_atomically(path, j.dump(1, '\t') + "\n");
}

// ---------------------------------------------------------------- composition

VertexAnnotations compose_vertex_annotations(const ScanNetAggregation& aggregation,
                                             const ScanNetSegmentation& segmentation,
                                             const ScanNetLabelMap* label_map, const AnnotationSources& sources) {
  const std::unordered_set<uint32_t> known_segments(segmentation.seg_indices.begin(), segmentation.seg_indices.end());
  std::unordered_map<uint32_t, size_t> group_of_segment;
  std::vector<uint16_t> group_nyu40(aggregation.seg_groups.size(), 0);
  size_t shared = 0;
  for (size_t gi = 0; gi < aggregation.seg_groups.size(); ++gi) {
    const ScanNetSegGroup& g = aggregation.seg_groups[gi];
    const std::string where = sources.aggregation + ": segGroups[" + std::to_string(gi) + "] (objectId " +
                              std::to_string(g.object_id) + ", \"" + g.label + "\")";
    if (g.object_id >= std::numeric_limits<uint16_t>::max()) {
      throw ScanError(where + ": objectId + 1 does not fit a 16-bit instance id");
    }
    if (label_map) {
      const auto nyu40 = label_map->nyu40_of_raw_category(g.label);
      if (!nyu40) throw ScanError(where + ": label \"" + g.label + "\" is not a raw_category of " + sources.label_map);
      group_nyu40[gi] = *nyu40;
    }
    for (const uint32_t s : g.segments) {
      if (!known_segments.count(s)) {
        throw ScanError(where + ": segment " + std::to_string(s) + " is not in " + sources.segmentation);
      }
      const auto [it, inserted] = group_of_segment.emplace(s, gi);
      if (!inserted && it->second != gi) {
        it->second = gi;  // the later group wins, as in ScanNet's scripts
        ++shared;
      }
    }
  }

  VertexAnnotations out;
  out.shared_segments = shared;
  const size_t nv = segmentation.seg_indices.size();
  out.instances.assign(nv, 0);
  if (label_map) out.nyu40_labels.assign(nv, 0);
  for (size_t v = 0; v < nv; ++v) {
    const auto it = group_of_segment.find(segmentation.seg_indices[v]);
    if (it == group_of_segment.end()) continue;
    out.instances[v] = static_cast<uint16_t>(aggregation.seg_groups[it->second].object_id + 1);
    if (label_map) out.nyu40_labels[v] = group_nyu40[it->second];
  }
  return out;
}

// ---------------------------------------------------------------- scan folders

bool ScanNetGroundTruthFiles::any() const {
  return !mesh.empty() || !labels_mesh.empty() || !segs.empty() || !aggregation.empty() || !label_map.empty();
}

ScanNetGroundTruthFiles scannet_ground_truth_paths(const fs::path& scan_dir, const std::string& scene) {
  ScanNetGroundTruthFiles f;
  f.mesh = scan_dir / (scene + "_vh_clean_2.ply");
  f.labels_mesh = scan_dir / (scene + "_vh_clean_2.labels.ply");
  f.segs = scan_dir / (scene + "_vh_clean_2.0.010000.segs.json");
  f.aggregation = scan_dir / (scene + ".aggregation.json");
  f.label_map = scan_dir / kScanNetLabelMapName;
  return f;
}

ScanNetGroundTruthFiles find_scannet_ground_truth(const fs::path& scan_dir, const std::string& scene) {
  ScanNetGroundTruthFiles f = scannet_ground_truth_paths(scan_dir, scene);
  auto keep_if_file = [](fs::path& p) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) p.clear();
  };
  keep_if_file(f.mesh);
  keep_if_file(f.labels_mesh);
  keep_if_file(f.segs);
  keep_if_file(f.aggregation);
  keep_if_file(f.label_map);
  if (f.label_map.empty()) {
    // ScanNet ships one label map for the data set: scans/<scene>/ sits two
    // levels below it.
    const fs::path dir = normalised_dir(scan_dir);
    for (const fs::path& up : {dir.parent_path(), dir.parent_path().parent_path()}) {
      fs::path candidate = up / kScanNetLabelMapName;
      keep_if_file(candidate);
      if (!candidate.empty()) {
        f.label_map = candidate;
        break;
      }
    }
  }
  return f;
}

ScanNetGroundTruth load_scannet_ground_truth(const fs::path& scan_dir, const std::string& scene) {
  ScanNetGroundTruth gt;
  gt.files = find_scannet_ground_truth(scan_dir, scene);
  const ScanNetGroundTruthFiles& f = gt.files;
  if (f.mesh.empty() && f.labels_mesh.empty()) {
    throw ScanError(scan_dir.string() + ": no ground-truth mesh (" + scene + "_vh_clean_2.ply or " + scene +
                    "_vh_clean_2.labels.ply)");
  }
  if (!f.mesh.empty()) gt.mesh = read_scannet_mesh_ply(f.mesh);
  if (!f.labels_mesh.empty()) {
    ScanNetLabeledMesh labeled = read_scannet_labels_ply(f.labels_mesh);
    if (f.mesh.empty()) {
      gt.mesh = std::move(labeled.mesh);
    } else {
      const std::string both = f.labels_mesh.string() + " and " + f.mesh.string();
      if (labeled.mesh.vertex_count() != gt.mesh.vertex_count()) {
        throw ScanError(both + " disagree: " + std::to_string(labeled.mesh.vertex_count()) + " vs " +
                        std::to_string(gt.mesh.vertex_count()) + " vertices");
      }
      // Bit for bit: both files hold the same float32 vertices in ScanNet.
      for (size_t v = 0; v < gt.mesh.vertex_count(); ++v) {
        if (std::memcmp(&labeled.mesh.positions[3 * v], &gt.mesh.positions[3 * v], 3 * sizeof(float)) != 0) {
          throw ScanError(both + " disagree: vertex " + std::to_string(v) + " is at a different position");
        }
      }
      if (labeled.mesh.indices != gt.mesh.indices) throw ScanError(both + " disagree: the faces differ");
    }
    gt.nyu40_labels = std::move(labeled.labels);
  }

  if (!f.aggregation.empty() && f.segs.empty()) {
    throw ScanError(f.aggregation.string() + ": its segmentation " + scene +
                    "_vh_clean_2.0.010000.segs.json is missing");
  }
  if (!f.segs.empty()) {
    ScanNetSegmentation segs = read_scannet_segs_json(f.segs);
    if (segs.seg_indices.size() != gt.mesh.vertex_count()) {
      throw ScanError(f.segs.string() + ": " + std::to_string(segs.seg_indices.size()) +
                      " segIndices, but the mesh has " + std::to_string(gt.mesh.vertex_count()) + " vertices");
    }
    if (!f.aggregation.empty()) {
      const ScanNetAggregation aggregation = read_scannet_aggregation_json(f.aggregation);
      std::optional<ScanNetLabelMap> label_map;
      if (!f.label_map.empty()) label_map = read_scannet_label_map(f.label_map);
      const AnnotationSources sources{f.aggregation.string(), f.segs.string(), f.label_map.string()};
      VertexAnnotations composed =
          compose_vertex_annotations(aggregation, segs, label_map ? &*label_map : nullptr, sources);
      gt.instances = std::move(composed.instances);
      // labels.ply, when present, is the per-vertex truth ScanNet published;
      // the composition still ran so that a label missing from the map is
      // reported either way.
      if (f.labels_mesh.empty()) gt.nyu40_labels = std::move(composed.nyu40_labels);
    }
    gt.segments = std::move(segs.seg_indices);
  }
  return gt;
}

}  // namespace semfuse::host
