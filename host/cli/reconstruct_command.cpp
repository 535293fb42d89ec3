// semfuse reconstruct SCAN -o OUT: fuse a scan's RGB-D frames into a TSDF
// volume on the GPU, mesh it, write OUT/mesh.ply, OUT/mesh.glb and
// OUT/report.json.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <nlohmann/json.hpp>

#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "host/cli/args.h"
#include "host/cli/commands.h"
#include "host/cli/interrupt.h"
#include "host/cli/progress.h"
#include "host/cli/validation_status.h"
#include "host/crf/crf_setup.h"
#include "host/io/atomic_file.h"
#include "host/io/gltf_writer.h"
#include "host/io/ply_writer.h"
#include "host/io/labelled_outputs.h"
#include "host/io/vertex_labels.h"
#include "host/pipeline/mesh_preview.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/pipeline/reconstruction.h"
#include "host/runtime/peak_memory.h"
#include "host/version.h"

namespace semfuse::host {
namespace {

constexpr const char* kUsage = R"(usage: semfuse reconstruct SCAN -o OUT [options]

Fuses the RGB-D frames of SCAN into a sparse TSDF volume on the GPU and
extracts a coloured triangle mesh. Writes OUT/mesh.ply, OUT/mesh.glb (glTF 2.0
binary, the parameters in asset.extras) and OUT/report.json (parameters,
device, frame counts, timings, mesh size, peak memory).

SCAN is a ScanNet .sens file, a ScanNet scene folder holding one, a folder
exported by ScanNet's SensReader (color/, depth/, pose/, intrinsic/), or a
folder of frame-NNNNNN.depth.png, .color.png|jpg, .pose.txt (camera-to-world)
and intrinsics.K.txt. `semfuse info SCAN` shows what semfuse finds there.

options:
  -o, --output DIR       output folder (created if needed)
  --voxel-size M         voxel edge in metres, 0.005 .. 0.1 (default 0.02)
  --trunc-voxels N       truncation band half-width in voxels, 1 .. 16 (default 4)
  --depth-min M          ignore depth below M metres (default 0.1)
  --depth-max M          ignore depth above M metres (default 4.0)
  --max-weight W         cap on a voxel's running-average weight, a whole number 1 .. 65535 (default 128)
  --gc-every N           free blocks without surface every N frames, 0 = never (default 32)
  --max-memory SIZE      GPU memory budget for the volume (with --semantics, its class
                         state too), e.g. 2G or 512M
                         (default: 3/4 of the device's memory)
  --frames START:END:STEP  which frames to use (default: all)
  --decode-threads N     threads decoding frames ahead of fusion (default 2);
                         0 decodes in turn with fusion (cleaner per-stage timings)
  --preview              also write OUT/preview.png, the mesh rendered from above
  --gpu-timings          GPU time per stage on every frame and for meshing, in report.json
                         (default: every 8th frame, meshing untimed: timestamps cost time)

semantic fusion (seed 002): per-voxel class confidences from a 2D source,
a labelled mesh (PLY `label` property, glTF _LABEL/_CONFIDENCE and one node
per class):
  --semantics SPEC       the per-frame class confidences; SPEC is one of
%SPECS%
  --classes SET          scannet20 (default), nyu40, or a file of `id name r g b` lines
  --weights MODE         adaptive (default: W^D(depth) * W^B at depth edges) or naive (1)
  --depth-weight C0,..,C4  the W^D polynomial in metres (default: shaped like the paper's Fig. 4)
  --semantic-band N      voxels within N voxels of a pixel's surface take its confidences,
                         at most the truncation band (default 0: the truncation band;
                         narrower is cheaper but scores lower)
  --color MODE           classes (default: the class palette) or rgb (camera colour)
  --export-probs         also write OUT/mesh.probs.npy (vertices x classes), mesh.probs.json and
                         mesh.reliability.npy (what `semfuse crf` reads)
  --crf                  refine the labels with the fully connected CRF on the GPU (seed 002, eq. 5-11)
  --crf-confusion FILE   the semantic kernel's confusion matrix: an eval.json of `semfuse eval` or
                         `true_id predicted_id weight` lines (default: the identity)
  --crf-set K=V,...      CRF settings: theta_p theta_c theta_n theta_s w_a w_n w_s lambda_r
                         floor_distance iterations (defaults 0.1 0.1 0.1 0.3 10 10 3 1.5 0.1 5)
  --no-floor-prior       no RANSAC floor plane (default: on when the classes have a floor)
  --quiet                no progress output
  -h, --help             this help

Environment: SEMFUSE_DEVICE=<index|name> picks the Vulkan device.
)";

}  // namespace

int reconstruct_command(int argc, char** argv) {
  const engine::Stopwatch command_clock;
  std::string output, voxel_size = "0.02", trunc = "4", depth_min = "0.1", depth_max = "4.0", max_weight = "128",
                      gc_every = "32", max_memory, frames, decode_threads = "2";
  std::string semantics, classes = "scannet20", weights = "adaptive", depth_weight, color = "classes",
              semantic_band = "0";
  bool quiet = false, help = false, preview = false, export_probs = false, gpu_timings = false;
  bool crf = false, no_floor_prior = false;
  std::string crf_confusion, crf_set;
  ArgParser args("semfuse reconstruct");
  args.option("--output", &output);
  args.option("--voxel-size", &voxel_size);
  args.option("--trunc-voxels", &trunc);
  args.option("--depth-min", &depth_min);
  args.option("--depth-max", &depth_max);
  args.option("--max-weight", &max_weight);
  args.option("--gc-every", &gc_every);
  args.option("--max-memory", &max_memory);
  args.option("--frames", &frames);
  args.option("--decode-threads", &decode_threads);
  args.flag("--quiet", &quiet);
  args.flag("--preview", &preview);
  args.flag("--gpu-timings", &gpu_timings);
  args.option("--semantics", &semantics);
  args.option("--classes", &classes);
  args.option("--weights", &weights);
  args.option("--depth-weight", &depth_weight);
  args.option("--semantic-band", &semantic_band);
  args.option("--color", &color);
  args.flag("--export-probs", &export_probs);
  args.flag("--crf", &crf);
  args.option("--crf-confusion", &crf_confusion);
  args.option("--crf-set", &crf_set);
  args.flag("--no-floor-prior", &no_floor_prior);
  args.flag("--help", &help);
  args.parse(argc, argv, 2);
  if (help) {
    // One accepted value per line, indented under the option.
    std::string specs = std::string("                           ") + kSemanticsSpecHelp;
    for (size_t at = specs.find("), "); at != std::string::npos; at = specs.find("), ", at)) {
      specs.replace(at, 3, ")\n                           ");
    }
    std::string usage = kUsage;
    usage.replace(usage.find("%SPECS%"), 7, specs);
    std::fputs(usage.c_str(), stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("semfuse reconstruct: expected one SCAN (see --help)");
  if (output.empty()) throw UsageError("semfuse reconstruct: -o OUT is required (see --help)");
  const std::filesystem::path scan_path = args.positionals()[0];
  const std::filesystem::path out_dir = output;

  ReconstructOptions options;
  options.tsdf.voxel_size = static_cast<float>(parse_number("--voxel-size", voxel_size));
  options.tsdf.truncation_voxels = static_cast<float>(parse_number("--trunc-voxels", trunc));
  options.tsdf.depth_min = static_cast<float>(parse_number("--depth-min", depth_min));
  options.tsdf.depth_max = static_cast<float>(parse_number("--depth-max", depth_max));
  options.tsdf.max_weight = static_cast<float>(parse_number("--max-weight", max_weight));
  options.tsdf.gc_every_frames = static_cast<uint32_t>(parse_number("--gc-every", gc_every));
  options.decode_threads = static_cast<unsigned>(parse_number("--decode-threads", decode_threads));
  options.gpu_timings = gpu_timings;
  if (!max_memory.empty()) options.max_memory_bytes = parse_memory_size("--max-memory", max_memory);
  if (!frames.empty()) options.frames = FrameSelection::parse(frames);
  try {
    options.tsdf.validate();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("semfuse reconstruct: ") + e.what());
  }

  ColorMode color_mode = ColorMode::classes;
  try {
    color_mode = parse_color_mode(color);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("semfuse reconstruct: ") + e.what());
  }
  if (semantics.empty() && export_probs) throw UsageError("semfuse reconstruct: --export-probs needs --semantics");
  if (semantics.empty() && crf) throw UsageError("semfuse reconstruct: --crf needs --semantics");

  const std::atomic<bool>& stop = install_interrupt_handler();
  const std::unique_ptr<ScanSource> scan = open_scan(scan_path);
  // The frames' 2-D annotations are decoded only where the segmenter reads
  // them (below): a run without semantics, or with a network's, has no use
  // for them.
  scan->set_read_annotations(false, false);
  if (!semantics.empty()) {
    auto sem = std::make_shared<SemanticOptions>();
    sem->classes = ClassSet::parse(classes);
    try {
      check_labelled_classes(sem->classes);
      if (weights == "naive") {
        sem->naive_weights = true;
      } else if (weights != "adaptive") {
        throw std::invalid_argument("--weights must be adaptive or naive, not '" + weights + "'");
      }
      if (!depth_weight.empty()) sem->depth_weight = DepthAccuracyCurve::parse(depth_weight);
      sem->band_voxels = static_cast<float>(parse_number("--semantic-band", semantic_band));
      if (!(sem->band_voxels >= 0.0f) || sem->band_voxels > 16.0f) {
        throw std::invalid_argument("--semantic-band must be in [0, 16] voxels, not " + semantic_band);
      }
      const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(scan_path);
      sem->segmenter = make_segmenter(semantics, scan->info(), sem->classes, label_map ? &*label_map : nullptr);
      const Segmenter::Annotations read = sem->segmenter->annotations_read();
      scan->set_read_annotations(read.labels, read.instances);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("semfuse reconstruct: ") + e.what());
    }
    options.semantics = sem;
    if (crf) {
      try {
        options.crf = crf_params_from_options(sem->classes, crf_confusion, crf_set, no_floor_prior);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("semfuse reconstruct: ") + e.what());
      }
    }
  }
  engine::vk::ContextOptions context_options;
  context_options.log_device = !quiet;
  engine::vk::Context context(context_options);
  std::filesystem::create_directories(out_dir);

  Reconstruction reconstruction(context, options);
  Progress progress("fusing", quiet);
  // The CRF's line starts once fusion's is finished.
  std::optional<Progress> crf_progress;
  reconstruction.set_crf_progress([&](size_t done, size_t total) {
    if (!crf_progress) {
      progress.finish();
      crf_progress.emplace("CRF", quiet, "steps", "steps/s");
    }
    crf_progress->update(done, total);
  });
  ReconstructResult result =
      reconstruction.run(*scan, [&](size_t done, size_t total) { progress.update(done, total); }, stop);
  if (crf_progress) {
    crf_progress->finish();
  } else {
    progress.finish();
  }
  if (result.interrupted) {
    std::fprintf(stderr, "semfuse reconstruct: interrupted; nothing written to %s\n", out_dir.string().c_str());
    return 130;
  }

  const nlohmann::json parameters = {{"voxel_size", options.tsdf.voxel_size},
                                     {"trunc_voxels", options.tsdf.truncation_voxels},
                                     {"truncation_m", options.tsdf.truncation()},
                                     {"depth_min", options.tsdf.depth_min},
                                     {"depth_max", options.tsdf.depth_max},
                                     {"max_weight", options.tsdf.max_weight},
                                     {"gc_every_frames", options.tsdf.gc_every_frames},
                                     {"frames", frames.empty() ? "all" : frames}};
  nlohmann::json semantic_report;
  const std::string crf_confusion_source = crf_confusion.empty() ? "identity" : crf_confusion;
  const engine::Stopwatch write_clock;
  if (options.semantics) {
    const SemanticOptions& sem = *options.semantics;
    semantic_report = {{"spec", semantics},
                       {"source", sem.segmenter->describe()},
                       {"classes", classes},
                       {"class_count", sem.classes.size()},
                       {"weights", sem.naive_weights ? "naive" : "adaptive"},
                       {"depth_weight", sem.depth_weight.to_string()},
                       {"band_voxels", sem.band_voxels},
                       {"bytes_per_voxel", result.semantic_bytes_per_voxel},
                       {"color", color_mode_name(color_mode)}};
    if (result.crf_stats) {
      semantic_report["crf"] = crf_report(*options.crf, *result.crf_stats, crf_confusion_source);
    }
    if (result.segmenter_stats) {
      semantic_report["source_2d"] = {{"frames", result.segmenter_stats->frames},
                                      {"mean_iou", result.segmenter_stats->mean_iou},
                                      {"pixel_accuracy", result.segmenter_stats->pixel_accuracy()}};
    }
    LabelledOutputOptions out;
    out.colors = color_mode;
    out.export_probs = export_probs;
    write_labelled_outputs(out_dir, result.mesh, sem.classes, out,
                           {{"parameters", parameters}, {"semantics", semantic_report}});
    result.timings.add("write", write_clock.elapsed_ms());
  } else {
    write_ply(out_dir / "mesh.ply", result.mesh);
    result.timings.add("write", write_clock.elapsed_ms());
  }
  // setup: device, volume and pipelines; end_to_end: first frame read to mesh
  // written, the span the benchmark compares.
  result.timings.add("end_to_end", result.since_first_frame.elapsed_ms());
  result.timings.add("setup", command_clock.ms_until(result.since_first_frame.started()));

  if (!options.semantics) {
    // The glTF copy is timed on its own, after end_to_end: that span stays
    // comparable with the benchmark's Open3D runs, which write one PLY.
    const auto timed = result.timings.scope("write_glb");
    write_glb(out_dir / "mesh.glb", result.mesh, {{"parameters", parameters}});
  }
  if (preview) {
    const auto timed = result.timings.scope("preview");
    write_mesh_preview(context, result.mesh, out_dir / "preview.png");
  }

  nlohmann::json report;
  report["semfuse_version"] = kVersion;
  report["scan"] = std::filesystem::absolute(scan_path).string();
  report["layout"] = scan->info().layout;
  report["device"] = context.device_name();
  report["device_type"] = engine::vk::device_type_name(context.device_summary().type);
  report["parameters"] = parameters;
  if (options.semantics) report["semantics"] = semantic_report;
  if (result.crf_stats) {
    report["crf"] = crf_report_with_timings(*options.crf, *result.crf_stats, crf_confusion_source);
    report["semantics"]["crf"] = report["crf"];
  }
  report["frames"] = {{"total", result.frames_total},
                      {"integrated", result.frames_integrated},
                      {"skipped", result.frames_skipped}};
  report["timings_ms"] = result.timings.to_json();
  report["mesh"] = {{"vertices", result.mesh.vertex_count()}, {"triangles", result.mesh.triangle_count()}};
  report["volume"] = {{"blocks", result.live_blocks},
                      {"bytes", result.volume_bytes},
                      {"out_of_range_blocks", result.out_of_range_blocks}};
  report["memory"] = peak_memory_report(context);
  write_file_atomically(out_dir / "report.json", report.dump(2) + "\n");

  if (result.out_of_range_blocks > 0) {
    std::fprintf(stderr,
                 "semfuse: warning: %llu block visits lay more than 2^20 blocks from the origin and were left out "
                 "(poses far from the origin?)\n",
                 static_cast<unsigned long long>(result.out_of_range_blocks));
  }
  if (!quiet) {
    std::fprintf(stderr, "semfuse: %zu frames fused (%zu skipped), %zu vertices, %zu triangles -> %s, %s\n",
                 result.frames_integrated, result.frames_skipped, result.mesh.vertex_count(),
                 result.mesh.triangle_count(), (out_dir / "mesh.ply").string().c_str(),
                 (out_dir / "mesh.glb").string().c_str());
  }
  return exit_status_after_validation(context, 0);
}

}  // namespace semfuse::host
