#include "host/eval/scene_evaluation.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "engine/util/stopwatch.h"
#include "host/eval/confusion_image.h"
#include "host/eval/labelled_points.h"
#include "host/eval/scannet_benchmark.h"
#include "host/runtime/atomic_file.h"
#include "host/scan/class_names.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

void check_length(const char* what, double metres) {
  if (!(metres > 0.0) || !std::isfinite(metres)) {
    throw std::invalid_argument(std::string(what) + " must be a positive number of metres, not " +
                                std::to_string(metres));
  }
}

// The folder a scan path names (a file in it names its folder), without a
// trailing separator so its name is the scene's.
fs::path scan_folder(const fs::path& scan) {
  std::error_code ec;
  if (!fs::exists(scan, ec)) throw ScanError(scan.string() + ": no such file or folder");
  fs::path dir = fs::absolute(scan).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  if (!fs::is_directory(dir, ec)) dir = dir.parent_path();
  return dir;
}

Json number_or_null(double v) { return std::isnan(v) ? Json(nullptr) : Json(v); }

std::string path_text(const fs::path& p) { return p.empty() ? std::string() : fs::absolute(p).lexically_normal().string(); }

Json class_table(const SemanticConfusion& confusion, bool with_share) {
  const std::vector<std::string> names = scored_class_names(confusion);
  Json rows = Json::array();
  for (const ClassScore& s : confusion.scores()) {
    const size_t i = *confusion.index_of(s.id);
    Json row;
    row["id"] = s.id;
    row["name"] = names[i];
    row["iou"] = number_or_null(s.iou);
    row["accuracy"] = number_or_null(s.accuracy);
    row["tp"] = s.tp;
    row["fp"] = s.fp;
    row["fn"] = s.fn;
    row["gt_count"] = s.gt_count;
    row["predicted_count"] = s.pred_count;
    row["unknown_predictions"] = confusion.at(i, confusion.unknown_column());
    if (with_share) {
      row["share"] = confusion.scored() == 0
                         ? Json(nullptr)
                         : Json(static_cast<double>(s.gt_count) / static_cast<double>(confusion.scored()));
    }
    rows.push_back(row);
  }
  return rows;
}

Json confusion_json(const SemanticConfusion& confusion) {
  Json columns = Json::array();
  for (uint16_t id : confusion.class_ids()) columns.push_back(id);
  columns.push_back("unknown");
  Json counts = Json::array();
  for (size_t r = 0; r < confusion.class_count(); ++r) {
    Json row = Json::array();
    for (size_t c = 0; c < confusion.column_count(); ++c) row.push_back(confusion.at(r, c));
    counts.push_back(row);
  }
  return {{"rows", confusion.class_ids()}, {"columns", columns}, {"counts", counts}};
}

Json voxel_json(const VoxelEvaluation& v) {
  Json j;
  j["voxel_size"] = v.voxel_size;
  j["global_accuracy"] = number_or_null(v.confusion.global_accuracy());
  j["mean_class_accuracy"] = number_or_null(v.confusion.mean_class_accuracy());
  j["miou"] = number_or_null(v.confusion.mean_iou());
  j["classes_in_miou"] = v.confusion.iou_class_count();
  j["voxels"] = {{"ground_truth", v.gt_voxels},
                 {"ground_truth_unannotated", v.gt_unannotated},
                 {"ground_truth_without_prediction", v.gt_without_prediction},
                 {"predicted", v.predicted_voxels},
                 {"predicted_without_ground_truth", v.predicted_without_gt},
                 {"counted", v.counted}};
  j["classes"] = class_table(v.confusion, false);
  j["confusion"] = confusion_json(v.confusion);
  return j;
}

std::string score_text(double v, int width = 6) {
  char text[32];
  if (std::isnan(v)) {
    std::snprintf(text, sizeof(text), "%*s", width, "-");
  } else {
    std::snprintf(text, sizeof(text), "%*.3f", width, v);
  }
  return text;
}

}  // namespace

std::vector<std::string> scored_class_names(const SemanticConfusion& confusion) {
  std::vector<std::string> names;
  for (uint16_t id : confusion.class_ids()) {
    if (const auto i = scannet20_index_of_nyu40(id)) {
      names.emplace_back(scannet20_classes()[*i].name);
    } else if (id >= 1 && id <= kNyu40ClassCount) {
      names.emplace_back(nyu40_class_name(id));
    } else {
      names.push_back("class " + std::to_string(id));
    }
  }
  return names;
}

void check_prediction_exists(const fs::path& prediction) {
  std::error_code ec;
  if (!fs::exists(prediction, ec)) {
    throw ScanError(prediction.string() + ": no such file (the prediction: a PLY whose vertices carry x y z and label)");
  }
}

SceneEvaluation evaluate_scene(const SceneEvalOptions& options) {
  check_length("the distance bound", options.max_distance);
  check_length("the voxel size", options.voxel_size);
  check_length("seed 000's voxel size", options.seed000_voxel_size);
  SceneEvaluation e;
  e.options = options;

  engine::Stopwatch clock;
  check_prediction_exists(options.prediction);
  const LabelledPoints prediction = read_labelled_points_ply(options.prediction);
  e.scan_dir = scan_folder(options.scan);
  e.scene = options.scene.empty() ? e.scan_dir.filename().string() : options.scene;
  ScanNetGroundTruth gt = load_scannet_ground_truth(e.scan_dir, e.scene);
  e.ground_truth_files = gt.files;
  if (gt.nyu40_labels.empty()) {
    throw ScanError(e.scan_dir.string() + ": no ground-truth labels for " + e.scene + " (needs " + e.scene +
                    "_vh_clean_2.labels.ply, or " + e.scene + ".aggregation.json with " + e.scene +
                    "_vh_clean_2.0.010000.segs.json and scannetv2-labels.combined.tsv)");
  }
  e.gt_vertices = gt.mesh.vertex_count();
  e.predicted_vertices = prediction.size();
  e.read_ms = clock.elapsed_ms();

  clock.restart();
  e.transfer = transfer_nearest_labels(gt.mesh.positions, prediction, options.max_distance);
  e.benchmark = SemanticConfusion::scannet20();
  accumulate_vertex_labels(*e.benchmark, gt.nyu40_labels, e.transfer.labels);
  e.transfer_ms = clock.elapsed_ms();

  clock.restart();
  const LabelledPoints truth{std::move(gt.mesh.positions), std::move(gt.nyu40_labels)};
  const std::vector<uint16_t> ids = e.benchmark->class_ids();
  e.voxels = evaluate_voxels(truth, prediction, options.voxel_size, ids);
  e.seed000 = evaluate_voxels(truth, prediction, options.seed000_voxel_size, ids);
  e.voxel_ms = clock.elapsed_ms();
  return e;
}

SceneEvalOutputs scene_eval_outputs(const fs::path& out_dir, const std::string& scene) {
  return {out_dir / "eval.json", out_dir / "eval" / (scene + ".txt"), out_dir / "eval" / "confusion.png"};
}

void write_scene_evaluation(const SceneEvaluation& e, const SceneEvalOutputs& outputs) {
  write_scene_evaluation(e, outputs, outputs);
}

void write_scene_evaluation(const SceneEvaluation& e, const SceneEvalOutputs& outputs,
                            const SceneEvalOutputs& written_to) {
  fs::create_directories(written_to.benchmark_labels.parent_path());
  fs::create_directories(written_to.confusion_png.parent_path());
  write_benchmark_labels(written_to.benchmark_labels, e.transfer.labels);
  const std::vector<std::string> names = scored_class_names(*e.benchmark);
  char title[256];
  std::snprintf(title, sizeof(title), "%s: ScanNet benchmark protocol, rows ground truth, columns prediction (%% of row)",
                e.scene.c_str());
  write_confusion_png(written_to.confusion_png, *e.benchmark, names, title);
  // Last, so a complete eval.json means every other file is in place.
  write_file_atomically(written_to.json, scene_evaluation_json(e, outputs).dump(2) + "\n");
}

Json scene_evaluation_json(const SceneEvaluation& e, const SceneEvalOutputs& outputs) {
  Json j;
  j["scene"] = e.scene;
  j["prediction"] = {{"file", path_text(e.options.prediction)}, {"vertices", e.predicted_vertices}};
  const ScanNetGroundTruthFiles& f = e.ground_truth_files;
  Json files;
  if (!f.mesh.empty()) files["mesh"] = path_text(f.mesh);
  if (!f.labels_mesh.empty()) files["labels_mesh"] = path_text(f.labels_mesh);
  if (!f.segs.empty()) files["segs"] = path_text(f.segs);
  if (!f.aggregation.empty()) files["aggregation"] = path_text(f.aggregation);
  if (!f.label_map.empty()) files["label_map"] = path_text(f.label_map);
  j["ground_truth"] = {{"scan", path_text(e.scan_dir)}, {"files", files}, {"vertices", e.gt_vertices}};
  j["parameters"] = {{"max_distance", e.options.max_distance},
                     {"voxel_size", e.options.voxel_size},
                     {"seed000_voxel_size", e.options.seed000_voxel_size},
                     {"classes", "scannet20"}};

  const SemanticConfusion& b = *e.benchmark;
  Json scannet;
  scannet["protocol"] =
      "ScanNet 3D semantic label benchmark (evaluate_semantic_label.py): labels moved to every ground-truth vertex "
      "from the nearest predicted vertex within max_distance (else 0)";
  scannet["miou"] = number_or_null(b.mean_iou());
  scannet["classes_in_miou"] = b.iou_class_count();
  scannet["vertex_accuracy"] = number_or_null(b.global_accuracy());
  scannet["transfer"] = {{"max_distance", e.transfer.max_distance},
                         {"matched", e.transfer.matched},
                         {"unmatched", e.gt_vertices - e.transfer.matched},
                         {"mean_distance", e.transfer.mean_distance},
                         {"same_vertices", e.transfer.same_vertices}};
  scannet["vertices"] = {{"scored", b.scored()}, {"ignored", b.ignored()}};
  scannet["classes"] = class_table(b, false);
  scannet["confusion"] = confusion_json(b);
  j["scannet"] = scannet;

  Json voxel = voxel_json(*e.voxels);
  voxel["protocol"] =
      "seed 002 section 6.3: both meshes voxelised as point clouds, majority label per voxel, voxels empty on "
      "either side or unannotated in the ground truth not counted";
  j["voxel"] = voxel;

  const SemanticConfusion& s = e.seed000->confusion;
  Json seed000;
  seed000["protocol"] =
      "seed 000 section IV-B: voxel label accuracy per class at 4.8 cm, averaged weighted by class share and "
      "unweighted";
  seed000["voxel_size"] = e.seed000->voxel_size;
  seed000["weighted_accuracy"] = number_or_null(s.weighted_class_accuracy());
  seed000["unweighted_accuracy"] = number_or_null(s.mean_class_accuracy());
  seed000["voxels"] = voxel_json(*e.seed000)["voxels"];
  seed000["classes"] = class_table(s, true);
  j["seed000"] = seed000;

  j["outputs"] = {{"eval_json", path_text(outputs.json)},
                  {"benchmark_labels", path_text(outputs.benchmark_labels)},
                  {"confusion_png", path_text(outputs.confusion_png)}};
  j["timings_ms"] = {{"read", e.read_ms}, {"transfer_and_score", e.transfer_ms}, {"voxels", e.voxel_ms}};
  return j;
}

std::string scene_evaluation_table(const SceneEvaluation& e) {
  const SemanticConfusion& b = *e.benchmark;
  const SemanticConfusion& v = e.voxels->confusion;
  const SemanticConfusion& s = e.seed000->confusion;
  const std::vector<std::string> names = scored_class_names(b);
  std::string out;
  char line[1024];
  auto add = [&](const char* format, auto... args) {
    std::snprintf(line, sizeof(line), format, args...);
    out += line;
  };
  add("scene %s: %zu ground-truth vertices, %zu predicted vertices\n", e.scene.c_str(), e.gt_vertices,
      e.predicted_vertices);
  if (e.transfer.same_vertices) {
    add("transfer: the prediction is on the ground-truth vertices; labels taken vertex for vertex\n");
  } else {
    const double percent =
        e.gt_vertices == 0 ? 0.0 : 100.0 * static_cast<double>(e.transfer.matched) / static_cast<double>(e.gt_vertices);
    add("transfer: %zu of %zu ground-truth vertices (%.1f%%) have a prediction within %.3f m (mean %.4f m)\n",
        e.transfer.matched, e.gt_vertices, percent, e.transfer.max_distance, e.transfer.mean_distance);
  }
  add("\n%-16s %8s %17s | %7s %7s | %7s %7s\n", "", "ScanNet", "", "voxel", "", "4.8 cm", "");
  add("%-16s %8s %17s | %7s %7s | %7s %7s\n", "class", "IoU", "(tp/tp+fp+fn)", "IoU", "acc", "acc", "share");
  for (size_t c = 0; c < b.class_count(); ++c) {
    const ClassScore bs = b.score(c), vs = v.score(c), ss = s.score(c);
    char counts[40];
    std::snprintf(counts, sizeof(counts), "(%llu/%llu)", static_cast<unsigned long long>(bs.tp),
                  static_cast<unsigned long long>(bs.tp + bs.fp + bs.fn));
    const double share = s.scored() == 0 ? std::nan("") : static_cast<double>(ss.gt_count) / static_cast<double>(s.scored());
    add("%-16s %s   %17s | %s  %s | %s  %s\n", names[c].c_str(), score_text(bs.iou, 6).c_str(), counts,
        score_text(vs.iou).c_str(), score_text(vs.accuracy).c_str(), score_text(ss.accuracy).c_str(),
        score_text(share).c_str());
  }
  add("\nScanNet benchmark: mIoU %s over %zu classes (vertex accuracy %s; %llu vertices scored, %llu ignored)\n",
      score_text(b.mean_iou(), 0).c_str(), b.iou_class_count(), score_text(b.global_accuracy(), 0).c_str(),
      static_cast<unsigned long long>(b.scored()), static_cast<unsigned long long>(b.ignored()));
  add("seed 002 voxels (%.3f m): accuracy %s, mAcc %s, mIoU %s (%zu voxels counted)\n", e.voxels->voxel_size,
      score_text(v.global_accuracy(), 0).c_str(), score_text(v.mean_class_accuracy(), 0).c_str(),
      score_text(v.mean_iou(), 0).c_str(), e.voxels->counted);
  add("seed 000 voxels (%.3f m): weighted accuracy %s, unweighted %s (%zu voxels counted)\n", e.seed000->voxel_size,
      score_text(s.weighted_class_accuracy(), 0).c_str(), score_text(s.mean_class_accuracy(), 0).c_str(),
      e.seed000->counted);
  return out;
}

}  // namespace semfuse::host
