#pragma once
// One scene's semantic evaluation, start to finish: read the prediction (a
// labelled PLY) and the scan's ScanNet ground truth, score them under the
// three protocols (ScanNet's vertex benchmark, seed 002's voxels, seed
// 000's 4.8 cm voxels) and write what `semfuse eval` promises:
//
//   OUT/eval.json             every number, the parameters and the files used
//   OUT/eval/<scene>.txt      the benchmark's per-vertex prediction file
//   OUT/eval/confusion.png    the benchmark protocol's confusion matrix
//
// all atomically. The scored classes are ScanNet's 20 (VALID_CLASS_IDS).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "host/eval/label_transfer.h"
#include "host/eval/semantic_confusion.h"
#include "host/eval/voxel_evaluation.h"
#include "host/scan/scannet_annotations.h"

namespace semfuse::host {

struct SceneEvalOptions {
  std::filesystem::path prediction;  // a PLY with x y z and label per vertex
  std::filesystem::path scan;        // the scan folder holding the ground truth (or a file in it)
  std::string scene;                 // empty: the scan folder's name
  double max_distance = 0.05;        // label transfer bound, metres
  double voxel_size = 0.05;          // seed 002's voxel, metres
  double seed000_voxel_size = 0.048; // seed 000's voxel, metres
};

struct SceneEvaluation {
  SceneEvalOptions options;
  std::string scene;
  std::filesystem::path scan_dir;
  ScanNetGroundTruthFiles ground_truth_files;
  size_t gt_vertices = 0, predicted_vertices = 0;
  LabelTransfer transfer;                        // the prediction on the ground-truth vertices
  std::optional<SemanticConfusion> benchmark;    // ScanNet's protocol over the transferred labels
  std::optional<VoxelEvaluation> voxels;         // seed 002
  std::optional<VoxelEvaluation> seed000;        // seed 000
  double read_ms = 0, transfer_ms = 0, voxel_ms = 0;
};

// Throws ScanError naming the file for a missing or unreadable prediction, a
// PLY without `label`, a scan without a ground-truth mesh or without
// ground-truth labels; std::invalid_argument for bad parameters.
SceneEvaluation evaluate_scene(const SceneEvalOptions& options);

// The name each scored class goes by in tables and images.
std::vector<std::string> scored_class_names(const SemanticConfusion& confusion);

struct SceneEvalOutputs {
  std::filesystem::path json, benchmark_labels, confusion_png;
};
// The paths under `out_dir`, and writing them (eval/ is created). eval.json
// names the files `outputs`; they are written at `written_to` (by default
// the same), which `semfuse eval` points at its output folder's staging
// folder (host/runtime/output_folder.h).
SceneEvalOutputs scene_eval_outputs(const std::filesystem::path& out_dir, const std::string& scene);
void write_scene_evaluation(const SceneEvaluation& evaluation, const SceneEvalOutputs& outputs);
void write_scene_evaluation(const SceneEvaluation& evaluation, const SceneEvalOutputs& outputs,
                            const SceneEvalOutputs& written_to);
// The check evaluate_scene makes first: ScanError naming `prediction` when
// there is no such file.
void check_prediction_exists(const std::filesystem::path& prediction);

// eval.json's contents (NaN scores are null).
nlohmann::ordered_json scene_evaluation_json(const SceneEvaluation& evaluation, const SceneEvalOutputs& outputs);
// The table `semfuse eval` prints.
std::string scene_evaluation_table(const SceneEvaluation& evaluation);

}  // namespace semfuse::host
