// semfuse eval OUT --gt SCAN: scores a labelled mesh against a scan's ScanNet
// ground truth (host/eval/scene_evaluation.h) and prints the table. CPU only.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "host/cli/commands.h"
#include "host/cli/output_sets.h"
#include "host/eval/scene_evaluation.h"
#include "host/runtime/output_folder.h"

namespace semfuse::host {
namespace {

constexpr const char* kAbout = R"(Scores the labelled mesh OUT/mesh.ply (vertices with x y z and a label: an
nyu40 id, 0 = unlabelled, as in ScanNet's *_vh_clean_2.labels.ply) against
the ScanNet ground truth of SCAN (<scene>_vh_clean_2.ply with .labels.ply, or
aggregation.json + segs.json + scannetv2-labels.combined.tsv), over ScanNet's
20 benchmark classes, three ways:

  ScanNet benchmark   each ground-truth vertex takes the label of the nearest
                      predicted vertex within --max-distance (else 0, no
                      prediction); IoU = TP / (TP + FP + FN) per class as
                      evaluate_semantic_label.py computes it; mIoU over the
                      classes present in the ground truth or the prediction
  seed 002 voxels     both voxelised (--voxel-size, majority label per voxel):
                      global accuracy, mean class accuracy, IoU, mIoU
  seed 000 voxels     voxel accuracy at 4.8 cm, weighted by class share and not

Writes OUT/eval.json (every number, the parameters, the files used),
OUT/eval/<scene>.txt (one nyu40 id per ground-truth vertex, the file the
ScanNet benchmark takes) and OUT/eval/confusion.png (rows ground truth,
columns prediction, row-normalised).)";

int evaluate(const std::filesystem::path& out_dir, SceneEvalOptions options, const std::string& pred, bool quiet) {
  options.prediction = pred.empty() ? out_dir / "mesh.ply" : std::filesystem::path(pred);
  // OUT holds the prediction unless --pred names one: its absence is the
  // error to report, before OUT is opened as the output folder.
  if (pred.empty()) check_prediction_exists(options.prediction);
  OutputFolder folder(out_dir, evaluation_outputs());
  const SceneEvaluation evaluation = evaluate_scene(options);
  const SceneEvalOutputs outputs = scene_eval_outputs(out_dir, evaluation.scene);
  write_scene_evaluation(evaluation, outputs, scene_eval_outputs(folder.staging(), evaluation.scene));
  folder.publish();
  if (!quiet) {
    std::fputs(scene_evaluation_table(evaluation).c_str(), stdout);
    std::printf("wrote %s, %s, %s\n", outputs.json.string().c_str(), outputs.benchmark_labels.string().c_str(),
                outputs.confusion_png.string().c_str());
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

void add_eval_command(CommandLine& semfuse) {
  struct Args {
    std::string out, gt, pred;
    SceneEvalOptions options;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  SceneEvalOptions& o = args->options;
  CLI::App& cmd = semfuse.add_command(
      "eval", "score OUT/mesh.ply's labels against SCAN's ground truth (ScanNet protocol)", kAbout, [args] {
        args->options.scan = args->gt;
        return evaluate(args->out, args->options, args->pred, args->quiet);
      });
  cmd.add_option("OUT", args->out, "the output folder: OUT/mesh.ply is scored, the results are written there")
      ->required();
  cmd.add_option("--gt", args->gt, "the scan folder holding the ground truth")->type_name("SCAN")->required();
  cmd.add_option("--pred", args->pred, "score this labelled PLY instead of OUT/mesh.ply")->type_name("FILE.ply");
  cmd.add_option("--scene", o.scene, "the scene's file prefix (default: SCAN's folder name)")->type_name("NAME");
  cmd.add_option("--max-distance", o.max_distance, "label transfer bound in metres")
      ->type_name("M")
      ->check(above(0.0, 10.0));
  cmd.add_option("--voxel-size", o.voxel_size, "seed 002's voxel edge in metres")
      ->type_name("M")
      ->check(above(0.0, 10.0));
  cmd.add_flag("--quiet", args->quiet, "print nothing; only write the files");
}

}  // namespace semfuse::host
