#include "host/crf/crf_setup.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "host/io/gltf_reader.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/confusion_matrix.h"
#include "host/segmenters/npy_file.h"

namespace semfuse::host {
namespace {

std::vector<float> from_eval_json(const std::filesystem::path& path, const ClassSet& classes) {
  nlohmann::json j;
  try {
    std::ifstream in(path);
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw ScanError(path.string() + ": not JSON (" + e.what() + ")");
  }
  const nlohmann::json* c = nullptr;
  if (j.contains("scannet") && j["scannet"].contains("confusion")) c = &j["scannet"]["confusion"];
  if (!c || !c->contains("rows") || !c->contains("columns") || !c->contains("counts")) {
    throw ScanError(path.string() + ": no scannet.confusion {rows, columns, counts} (an eval.json of `semfuse eval`?)");
  }
  const size_t C = classes.size();
  std::vector<double> w(C * C, 0.0);
  const auto& rows = (*c)["rows"];
  const auto& columns = (*c)["columns"];
  const auto& counts = (*c)["counts"];
  if (!rows.is_array() || !columns.is_array() || !counts.is_array() || counts.size() != rows.size()) {
    throw ScanError(path.string() + ": scannet.confusion's counts do not match its rows");
  }
  for (size_t r = 0; r < rows.size(); ++r) {
    if (!rows[r].is_number_unsigned()) throw ScanError(path.string() + ": confusion row ids must be class ids");
    const auto a = classes.index_of(rows[r].get<uint16_t>());
    if (!counts[r].is_array() || counts[r].size() != columns.size()) {
      throw ScanError(path.string() + ": confusion row " + std::to_string(r) + " has the wrong length");
    }
    if (!a) continue;
    for (size_t k = 0; k < columns.size(); ++k) {
      if (!columns[k].is_number_unsigned()) continue;  // "unknown"
      const auto b = classes.index_of(columns[k].get<uint16_t>());
      const double v = counts[r][k].get<double>();
      if (!(v >= 0) || !std::isfinite(v)) throw ScanError(path.string() + ": a confusion count is negative or not finite");
      if (b) w[*a * C + *b] += v;
    }
  }
  std::vector<float> out(C * C, 0.0f);
  for (size_t a = 0; a < C; ++a) {
    double sum = 0;
    for (size_t b = 0; b < C; ++b) sum += w[a * C + b];
    for (size_t b = 0; b < C; ++b) out[a * C + b] = sum > 0 ? float(w[a * C + b] / sum) : (a == b ? 1.0f : 0.0f);
  }
  return out;
}

float parse_float(const std::string& name, const std::string& text) {
  size_t used = 0;
  float v = 0;
  try {
    v = std::stof(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument("--crf-set " + name + ": not a number: '" + text + "'");
  return v;
}

std::string value_text(float v) {
  std::ostringstream text;
  text.precision(7);
  text << v;
  return text.str();
}

// The CRF's inputs, checked as they are read: a value out of range is one
// line naming the file, the row and what is wrong, before any GPU work
// (issue 21: NaN, -5 and 1e30 probabilities were refined; a NaN weight ran
// the whole CRF, a NORMAL of 1e30 said only "CRF features out of range").

// A coordinate past this (metres) lies beyond any volume semfuse fuses
// (camera_checks.h: kMaxPoseTranslation).
constexpr float kMaxCoordinate = 1e6f;
// Normals are unit length; write_glb repairs its own to within 1e-4.
constexpr double kNormalTolerance = 1e-2;

void check_geometry(const engine::TriangleMesh& mesh, const std::filesystem::path& glb) {
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const float* p = &mesh.positions[3 * v];
    const float* n = &mesh.normals[3 * v];
    for (int k = 0; k < 3; ++k) {
      if (!(std::fabs(p[k]) <= kMaxCoordinate)) {
        throw ScanError(glb.string() + ": vertex " + std::to_string(v) + "'s POSITION (" + value_text(p[0]) + ", " +
                        value_text(p[1]) + ", " + value_text(p[2]) + ") is not within " + value_text(kMaxCoordinate) +
                        " m of the origin");
      }
    }
    const double length = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
    if (!(std::fabs(length - 1.0) <= kNormalTolerance)) {
      throw ScanError(glb.string() + ": vertex " + std::to_string(v) + "'s NORMAL (" + value_text(n[0]) + ", " +
                      value_text(n[1]) + ", " + value_text(n[2]) + ") is not of unit length");
    }
  }
}

// C(v): `classes` values a row, each a probability (fused averages may
// pass 1 by a rounding error).
constexpr float kMaxProbability = 1.0f + 1e-4f;

void check_probabilities(const std::vector<float>& values, const ClassSet& classes, const std::filesystem::path& npy) {
  const size_t C = classes.size();
  for (size_t i = 0; i < values.size(); ++i) {
    const float p = values[i];
    if (!(p >= 0.0f && p <= kMaxProbability)) {
      throw ScanError(npy.string() + ": row " + std::to_string(i / C) + " (a vertex of mesh.glb), column " +
                      std::to_string(i % C) + " (class " + classes[i % C].name + "): " + value_text(p) +
                      " is not a probability in 0 .. 1");
    }
  }
}

// W(v): one fused weight a row, finite and not negative.
void check_reliability(const std::vector<float>& values, const std::filesystem::path& npy) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!(values[i] >= 0.0f) || !std::isfinite(values[i])) {
      throw ScanError(npy.string() + ": row " + std::to_string(i) + " (a vertex of mesh.glb): " +
                      value_text(values[i]) + " is not a reliability weight (finite, at least 0)");
    }
  }
}

}  // namespace

std::vector<float> load_crf_confusion(const std::filesystem::path& path, const ClassSet& classes) {
  if (!std::filesystem::is_regular_file(path)) throw ScanError(path.string() + ": no such file");
  if (path.extension() == ".json") return from_eval_json(path, classes);
  const ConfusionMatrix m = ConfusionMatrix::from_file(path, classes);
  std::vector<float> out(classes.size() * classes.size());
  for (size_t a = 0; a < classes.size(); ++a) {
    for (size_t b = 0; b < classes.size(); ++b) out[a * classes.size() + b] = float(m.probability(a, b));
  }
  return out;
}

int32_t floor_class_index(const ClassSet& classes) {
  for (size_t i = 0; i < classes.size(); ++i) {
    if (classes[i].name == "floor") return int32_t(i);
  }
  return -1;
}

void apply_crf_setting(engine::CrfParams& p, const std::string& setting) {
  const size_t eq = setting.find('=');
  if (eq == std::string::npos) throw std::invalid_argument("--crf-set expects NAME=VALUE, not '" + setting + "'");
  const std::string name = setting.substr(0, eq), value = setting.substr(eq + 1);
  if (name == "iterations") {
    const float v = parse_float(name, value);
    if (v != std::floor(v) || v < 1 || v > 100) throw std::invalid_argument("--crf-set iterations must be in 1 .. 100");
    p.iterations = uint32_t(v);
    return;
  }
  float* target = name == "theta_p"          ? &p.theta_p
                  : name == "theta_c"        ? &p.theta_c
                  : name == "theta_n"        ? &p.theta_n
                  : name == "theta_s"        ? &p.theta_s
                  : name == "w_a"            ? &p.w_a
                  : name == "w_n"            ? &p.w_n
                  : name == "w_s"            ? &p.w_s
                  : name == "lambda_r"       ? &p.lambda_r
                  : name == "floor_distance" ? &p.floor.max_distance
                                             : nullptr;
  if (!target) {
    throw std::invalid_argument("--crf-set: unknown name '" + name +
                                "' (theta_p, theta_c, theta_n, theta_s, w_a, w_n, w_s, lambda_r, floor_distance, iterations)");
  }
  *target = parse_float(name, value);
}

void apply_crf_settings(engine::CrfParams& p, const std::string& settings) {
  size_t start = 0;
  while (start < settings.size()) {
    size_t end = settings.find(',', start);
    if (end == std::string::npos) end = settings.size();
    if (end > start) apply_crf_setting(p, settings.substr(start, end - start));
    start = end + 1;
  }
}

engine::CrfParams crf_params_from_options(const ClassSet& classes, const std::string& confusion_file,
                                          const std::string& settings, bool no_floor_prior) {
  engine::CrfParams p;
  if (!confusion_file.empty()) p.confusion = load_crf_confusion(confusion_file, classes);
  apply_crf_settings(p, settings);
  p.floor.floor_class = no_floor_prior ? -1 : floor_class_index(classes);
  p.validate(uint32_t(classes.size()));
  return p;
}

nlohmann::json crf_report(const engine::CrfParams& p, const engine::CrfStats& s, const std::string& confusion_source) {
  nlohmann::json floor = {{"class_index", p.floor.floor_class},
                          {"plane_found", s.floor.plane_found},
                          {"samples", s.floor.samples},
                          {"inliers", s.floor.inliers},
                          {"suppressed_vertices", s.floor.suppressed},
                          {"max_distance", p.floor.max_distance}};
  if (s.floor.plane_found) floor["plane"] = s.floor.plane;
  return {{"iterations", s.iterations},
          {"vertices", s.vertices},
          {"parameters",
           {{"theta_p", p.theta_p}, {"theta_c", p.theta_c}, {"theta_n", p.theta_n}, {"theta_s", p.theta_s},
            {"w_a", p.w_a}, {"w_n", p.w_n}, {"w_s", p.w_s}, {"lambda_r", p.lambda_r}}},
          {"confusion", confusion_source},
          // 24 unless the mesh is too large for that in one binding.
          {"classes_per_pass", std::min(4 * s.pass_groups, s.classes)},
          {"lattice_points",
           {{"appearance", s.appearance_lattice_points},
            {"smoothness", s.smoothness_lattice_points},
            {"semantic", s.semantic_lattice_points},
            {"total", s.lattice_points()}}},
          {"floor_prior", floor}};
}

nlohmann::json crf_report_with_timings(const engine::CrfParams& p, const engine::CrfStats& s,
                                       const std::string& confusion_source) {
  nlohmann::json report = crf_report(p, s, confusion_source);
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& st : s.gpu_stages) stages[st.stage] = st.milliseconds;
  report["time_ms"] = {{"total", s.total_ms}, {"model", s.model_ms}, {"lattice_build", s.build_ms}, {"inference", s.inference_ms}};
  report["gpu_ms"] = stages;
  return report;
}

LabelledFolder read_labelled_folder(const std::filesystem::path& dir, float lambda_r) {
  const auto glb = dir / "mesh.glb", npy = dir / "mesh.probs.npy", table = dir / "mesh.probs.json",
             rel = dir / "mesh.reliability.npy";
  if (!std::filesystem::is_directory(dir)) {
    throw ScanError(dir.string() + ": no such folder (semfuse crf reads an output folder of `semfuse reconstruct --export-probs`)");
  }
  for (const auto& f : {glb, npy, table}) {
    if (!std::filesystem::is_regular_file(f)) {
      throw ScanError(f.string() + ": no such file (write IN with `semfuse reconstruct --semantics ... --export-probs --color rgb`)");
    }
  }
  GlbContents contents = read_glb(glb);
  LabelledFolder out;
  out.extras = contents.extras;
  out.mesh = std::move(contents.mesh);
  const size_t n = out.mesh.vertex_count();
  if (out.mesh.normals.size() != 3 * n || out.mesh.colors.size() != 3 * n) {
    throw ScanError(glb.string() + ": the CRF needs per-vertex normals and colours");
  }
  check_geometry(out.mesh, glb);
  const std::string color = out.extras.is_object() && out.extras.contains("semantics") &&
                                    out.extras["semantics"].contains("color")
                                ? out.extras["semantics"]["color"].get<std::string>()
                                : "";
  if (color != "rgb") {
    throw ScanError(glb.string() + ": its vertex colours are " + (color.empty() ? "not known to be" : "the " + color + " palette, not") +
                    " camera colours, which the appearance kernel needs (reconstruct with --color rgb)");
  }
  nlohmann::json t;
  try {
    std::ifstream in(table);
    t = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw ScanError(table.string() + ": not JSON (" + e.what() + ")");
  }
  if (!t.contains("classes") || !t["classes"].is_array()) throw ScanError(table.string() + ": no classes list");
  std::vector<ClassInfo> infos;
  try {
    for (const auto& c : t["classes"]) {
      ClassInfo info;
      info.id = c.at("id").get<uint16_t>();
      info.name = c.at("name").get<std::string>();
      const auto rgb = c.at("color");
      info.color = {rgb.at(0).get<uint8_t>(), rgb.at(1).get<uint8_t>(), rgb.at(2).get<uint8_t>()};
      infos.push_back(info);
    }
  } catch (const nlohmann::json::exception& e) {
    throw ScanError(table.string() + ": a class entry lacks id, name or color (" + e.what() + ")");
  }
  try {
    out.classes = ClassSet(t.value("class_set", std::string("file")), infos);
  } catch (const std::invalid_argument& e) {
    throw ScanError(table.string() + ": " + e.what());
  }
  NpyArray probs = read_npy(npy);
  const size_t C = out.classes.size();
  if (probs.shape.size() != 2 || probs.shape[0] != n || probs.shape[1] != C) {
    throw ScanError(npy.string() + ": shape is not (" + std::to_string(n) + ", " + std::to_string(C) +
                    "), the vertices of mesh.glb by the classes of mesh.probs.json");
  }
  check_probabilities(probs.values, out.classes, npy);
  out.mesh.class_count = uint32_t(C);
  out.mesh.class_confidences = std::move(probs.values);
  if (std::filesystem::is_regular_file(rel)) {
    NpyArray r = read_npy(rel);
    if (r.values.size() != n) throw ScanError(rel.string() + ": not one value per vertex of mesh.glb");
    check_reliability(r.values, rel);
    out.mesh.reliability = std::move(r.values);
    out.had_reliability = true;
  } else {
    out.mesh.reliability.assign(n, lambda_r > 0 ? 1.0f / lambda_r : 1.0f);
  }
  out.colors = ColorMode::rgb;
  return out;
}

}  // namespace semfuse::host
