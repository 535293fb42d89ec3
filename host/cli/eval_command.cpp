// semfuse eval OUT --gt SCAN: scores a labelled mesh against a scan's ScanNet
// ground truth (host/eval/scene_evaluation.h) and prints the table. CPU only.
#include <cstdio>
#include <filesystem>
#include <string>

#include "host/cli/args.h"
#include "host/cli/commands.h"
#include "host/eval/scene_evaluation.h"

namespace semfuse::host {
namespace {

constexpr const char* kUsage = R"(usage: semfuse eval OUT --gt SCAN [options]

Scores the labelled mesh OUT/mesh.ply (vertices with x y z and a label: an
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
columns prediction, row-normalised).

options:
  --gt SCAN            the scan folder holding the ground truth (required)
  --pred FILE.ply      score this labelled PLY instead of OUT/mesh.ply
  --scene NAME         the scene's file prefix (default: SCAN's folder name)
  --max-distance M     label transfer bound in metres (default 0.05)
  --voxel-size M       seed 002's voxel edge in metres (default 0.05)
  --quiet              print nothing; only write the files
  -h, --help           this help
)";

double positive_length(const std::string& option, const std::string& text) {
  const double v = parse_number(option, text);
  if (!(v > 0.0) || v > 10.0) throw UsageError("semfuse eval: " + option + " must be in (0, 10] metres, not " + text);
  return v;
}

}  // namespace

int eval_command(int argc, char** argv) {
  std::string gt, pred, scene, max_distance = "0.05", voxel_size = "0.05";
  bool quiet = false, help = false;
  ArgParser args("semfuse eval");
  args.option("--gt", &gt);
  args.option("--pred", &pred);
  args.option("--scene", &scene);
  args.option("--max-distance", &max_distance);
  args.option("--voxel-size", &voxel_size);
  args.flag("--quiet", &quiet);
  args.flag("--help", &help);
  args.parse(argc, argv, 2);
  if (help) {
    std::fputs(kUsage, stdout);
    std::fflush(stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("semfuse eval: expected one OUT folder (see --help)");
  if (gt.empty()) throw UsageError("semfuse eval: --gt SCAN is required (see --help)");

  const std::filesystem::path out_dir = args.positionals()[0];
  SceneEvalOptions options;
  options.prediction = pred.empty() ? out_dir / "mesh.ply" : std::filesystem::path(pred);
  options.scan = gt;
  options.scene = scene;
  options.max_distance = positive_length("--max-distance", max_distance);
  options.voxel_size = positive_length("--voxel-size", voxel_size);

  const SceneEvaluation evaluation = evaluate_scene(options);
  const SceneEvalOutputs outputs = scene_eval_outputs(out_dir, evaluation.scene);
  write_scene_evaluation(evaluation, outputs);
  if (!quiet) {
    std::fputs(scene_evaluation_table(evaluation).c_str(), stdout);
    std::printf("wrote %s, %s, %s\n", outputs.json.string().c_str(), outputs.benchmark_labels.string().c_str(),
                outputs.confusion_png.string().c_str());
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace semfuse::host
