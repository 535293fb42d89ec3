// semfuse reconstruct SCAN -o OUT: fuse a scan's RGB-D frames into a TSDF
// volume on the GPU, mesh it, write OUT/mesh.ply, OUT/mesh.glb and
// OUT/report.json (host/cli/reconstruct_report.h). Here: the options, what
// the reconstruction is given from them, and the order of the outputs,
// published together (host/runtime/output_folder.h).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "engine/map/map_types.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "host/cli/commands.h"
#include "host/cli/crf_options.h"
#include "host/cli/depth_weight_option.h"
#include "host/cli/interrupt.h"
#include "host/cli/output_sets.h"
#include "host/cli/progress.h"
#include "host/cli/reconstruct_report.h"
#include "host/cli/validation_status.h"
#include "host/io/labelled_outputs.h"
#include "host/io/vertex_labels.h"
#include "host/pipeline/mesh_preview.h"
#include "host/pipeline/reconstruction.h"
#include "host/runtime/atomic_file.h"
#include "host/runtime/output_folder.h"
#include "host/segmenters/segmenter_factory.h"

namespace semfuse::host {
namespace {

namespace fs = std::filesystem;

constexpr const char* kAbout = R"(Fuses the RGB-D frames of SCAN into a sparse TSDF volume on the GPU and
extracts a coloured triangle mesh. Writes OUT/mesh.ply, OUT/mesh.glb (glTF 2.0
binary, the parameters in asset.extras) and OUT/report.json (parameters,
device, frame counts, timings, mesh size, peak memory).

SCAN is a ScanNet .sens file, a ScanNet scene folder holding one, a folder
exported by ScanNet's SensReader (color/, depth/, pose/, intrinsic/), or a
folder of frame-NNNNNN.depth.png, .color.png|jpg, .pose.txt (camera-to-world)
and intrinsics.K.txt. `semfuse info SCAN` shows what semfuse finds there.)";

constexpr const char* kSemanticOptions =
    "semantic fusion (seed 002): per-voxel class confidences from a 2D source, a labelled mesh (PLY `label` "
    "property, glTF _LABEL/_CONFIDENCE and one node per class)";

// The command line, parsed where a type says it all, kept as text where a
// parser (or the scan) gives it meaning later.
struct ReconstructArgs {
  std::string scan, out;
  ReconstructOptions options;  // the TSDF's settings, decode threads, GPU timings
  uint32_t max_weight = static_cast<uint32_t>(engine::TsdfParams{}.max_weight);  // a whole number here
  std::string max_memory, frames;
  bool preview = false, quiet = false;
  std::string semantics, classes = "scannet20", weights = "adaptive", depth_weight, color = "classes";
  float semantic_band = SemanticOptions{}.band_voxels;
  bool export_probs = false, crf = false;
  CrfOptions crf_options;
};

// The accepted --semantics values, one per line.
std::string semantics_help() {
  std::string specs = kSemanticsSpecHelp;
  for (size_t at = specs.find("), "); at != std::string::npos; at = specs.find("), ", at)) {
    specs.replace(at, 3, ")\n  ");
  }
  return "the per-frame class confidences; SPEC is one of\n  " + specs;
}

void declare_options(CLI::App& cmd, ReconstructArgs& args) {
  engine::TsdfParams& tsdf = args.options.tsdf;
  cmd.add_option("SCAN", args.scan, "the scan to fuse")->required();
  cmd.add_option("-o,--output", args.out, "output folder, created if needed")->type_name("OUT")->required();
  cmd.add_option("--voxel-size", tsdf.voxel_size, "voxel edge in metres")
      ->type_name("M")
      ->check(in_range(0.005f, 0.1f));
  cmd.add_option("--trunc-voxels", tsdf.truncation_voxels, "truncation band half-width in voxels")
      ->type_name("N")
      ->check(in_range(1.0f, 16.0f));
  cmd.add_option("--depth-min", tsdf.depth_min, "ignore depth below M metres")->type_name("M")->check(above(0.0f));
  cmd.add_option("--depth-max", tsdf.depth_max, "ignore depth above M metres")->type_name("M")->check(above(0.0f));
  cmd.add_option("--max-weight", args.max_weight, "cap on a voxel's running-average weight, kept in 16 bits")
      ->type_name("W")
      ->check(in_range<uint32_t>(1, engine::kMaxVoxelWeight));
  cmd.add_option("--gc-every", tsdf.gc_every_frames, "free blocks without surface every N frames, 0 = never")
      ->type_name("N")
      ->check(in_range<uint32_t>(0, 1000000));
  add_max_memory_option(cmd, args.max_memory);
  cmd.add_option("--frames", args.frames, "which frames to use (default: all)")
      ->option_text("START:END:STEP")
      ->check(parsed_by(FrameSelection::parse));
  cmd.add_option("--decode-threads", args.options.decode_threads,
                 "threads decoding frames ahead of fusion; 0 decodes in turn with fusion (cleaner per-stage timings)")
      ->type_name("N")
      ->check(in_range(0u, 64u));
  cmd.add_flag("--preview", args.preview, "also write OUT/preview.png, the mesh rendered from above");
  cmd.add_flag("--gpu-timings", args.options.gpu_timings,
               "GPU time per stage on every frame and for meshing, in report.json (default: every 8th frame, "
               "meshing untimed: timestamps cost time)");
  cmd.add_flag("--quiet", args.quiet, "no progress output");

  cmd.option_defaults()->group(kSemanticOptions);
  CLI::Option* semantics = cmd.add_option("--semantics", args.semantics, semantics_help())->type_name("SPEC");
  cmd.add_option("--classes", args.classes, "scannet20, nyu40, or a file of `id name r g b` lines")->type_name("SET");
  cmd.add_option("--weights", args.weights, "adaptive: W^D(depth) * W^B at depth edges; naive: 1")
      ->type_name("MODE")
      ->check(CLI::IsMember({"adaptive", "naive"}));
  cmd.add_option("--depth-weight", args.depth_weight,
                 "W^D: the polynomial C0,..,C4[@LO:HI] in metres; fit (fitted for the --semantics source on this "
                 "scan's 2D ground truth before fusion); or FILE.json from `semfuse fit-depth-weight --json` "
                 "(default: shaped like the paper's Fig. 4)")
      ->type_name("W")
      ->check(parsed_by(check_depth_weight_option));
  cmd.add_option("--semantic-band", args.semantic_band,
                 "voxels within N voxels of a pixel's surface take its confidences, at most the truncation band "
                 "(0: the truncation band; narrower is cheaper but scores lower)")
      ->type_name("N")
      ->check(in_range(0.0f, 16.0f));
  cmd.add_option("--color", args.color, "classes (the class palette) or rgb (camera colour)")
      ->type_name("MODE")
      ->check(parsed_by(parse_color_mode));
  cmd.add_flag("--export-probs", args.export_probs,
               "also write OUT/mesh.probs.npy (vertices x classes), mesh.probs.json and mesh.reliability.npy "
               "(what `semfuse crf` reads)")
      ->needs(semantics);
  cmd.add_flag("--crf", args.crf, "refine the labels with the fully connected CRF on the GPU (seed 002, eq. 5-11)")
      ->needs(semantics);
  add_crf_options(cmd, args.crf_options);
}

// The geometry's options, checked as a whole (the ranges leave the depth
// range's order to TsdfParams::validate).
ReconstructOptions geometry_options(const ReconstructArgs& args) {
  ReconstructOptions options = args.options;
  options.tsdf.max_weight = static_cast<float>(args.max_weight);
  if (!args.max_memory.empty()) options.max_memory_bytes = parse_memory_size(args.max_memory);
  if (!args.frames.empty()) options.frames = FrameSelection::parse(args.frames);
  usage_checked([&] { options.tsdf.validate(); });
  return options;
}

// Semantic fusion for `scan`: the classes, weights (a W^D fit runs here,
// over the selected `positions`) and the segmenter, which says which of the
// frames' 2-D annotations the scan is to decode. Null when `stop` was set
// during the fit.
std::shared_ptr<SemanticOptions> semantic_options(const ReconstructArgs& args, ScanSource& scan,
                                                  const std::vector<size_t>& positions, const std::atomic<bool>& stop,
                                                  DepthWeightChoice& depth_weight) {
  auto sem = std::make_shared<SemanticOptions>();
  sem->classes = ClassSet::parse(args.classes);
  usage_checked([&] { check_labelled_classes(sem->classes); });
  sem->naive_weights = args.weights == "naive";
  const DepthWeightRequest request{
      .option = args.depth_weight, .scan_path = args.scan, .semantics = args.semantics, .quiet = args.quiet};
  std::optional<DepthWeightChoice> choice = choose_depth_weight(request, scan, sem->classes, positions, stop);
  if (!choice) return nullptr;
  depth_weight = std::move(*choice);
  sem->depth_weight = depth_weight.curve;
  sem->band_voxels = args.semantic_band;
  const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(args.scan);
  sem->segmenter = usage_checked(
      [&] { return make_segmenter(args.semantics, scan.info(), sem->classes, label_map ? &*label_map : nullptr); });
  const Segmenter::Annotations read = sem->segmenter->annotations_read();
  scan.set_read_annotations(read.labels, read.instances);
  return sem;
}

// mesh.ply, mesh.glb and with --export-probs the probabilities, through one
// writer, into `staging` (OUT's staging folder). "write" (and end_to_end,
// which the benchmark compares) ends once the mesh is written: a labelled mesh's
// whole set, which is its result; for a plain mesh mesh.ply, as the
// benchmark's Open3D runs write one PLY, its .glb copy timed apart after
// end_to_end as "write_glb".
void write_meshes(const fs::path& staging, const ReconstructArgs& args, const ReconstructOptions& options,
                  const ReconstructReport& report, ReconstructResult& result) {
  const bool labelled = options.semantics != nullptr;
  LabelledOutputOptions out;
  out.colors = parse_color_mode(args.color);
  out.export_probs = args.export_probs;
  std::optional<LabelledOutputWriter> writer;
  auto write_rest = [&] {
    writer->write_glb();
    writer->write_probabilities();
    writer->commit();
  };
  {
    const auto timed = result.timings.scope("write");
    writer.emplace(staging, result.mesh, labelled ? options.semantics->classes : ClassSet::scannet20(), out,
                   report.glb_extras());
    writer->write_ply();
    if (labelled) write_rest();
  }
  // setup: device, volume and pipelines; end_to_end: first frame read to
  // mesh written.
  result.timings.add("end_to_end", result.since_first_frame.elapsed_ms());
  if (!labelled) {
    const auto timed = result.timings.scope("write_glb");
    write_rest();
  }
}

int reconstruct(const ReconstructArgs& args, const engine::Stopwatch& command_clock) {
  const fs::path out_dir = args.out;
  ReconstructOptions options = geometry_options(args);
  const std::atomic<bool>& stop = install_interrupt_handler();
  // Checked, locked and ready to be written before any work.
  OutputFolder folder(out_dir, mesh_folder_outputs("semfuse reconstruct"));
  const std::unique_ptr<ScanSource> scan = open_scan(args.scan);
  // Fusing no frames is surely a mistake: say so before any work.
  if (scan->info().frame_count == 0) throw ScanError(args.scan + ": holds no frames");
  const std::vector<size_t> positions = usage_checked([&] { return options.frames.positions(scan->info().frame_count); });
  // The frames' 2-D annotations are decoded only where the segmenter reads
  // them: a run without semantics, or with a network's, has no use for them.
  scan->set_read_annotations(false, false);
  DepthWeightChoice depth_weight;
  if (!args.semantics.empty()) {
    options.semantics = semantic_options(args, *scan, positions, stop, depth_weight);
    if (!options.semantics) {
      std::fprintf(stderr, "semfuse reconstruct: interrupted; nothing written to %s\n", out_dir.string().c_str());
      return 130;
    }
    if (args.crf) options.crf = args.crf_options.params_for(options.semantics->classes);
  }
  engine::vk::ContextOptions context_options;
  context_options.log_device = !args.quiet;
  engine::vk::Context context(context_options);

  Reconstruction reconstruction(context, options);
  Progress progress("fusing", args.quiet);
  // The CRF's line starts once fusion's is finished.
  std::optional<Progress> crf_progress;
  reconstruction.set_crf_progress([&](size_t done, size_t total) {
    if (!crf_progress) {
      progress.finish();
      crf_progress.emplace("CRF", args.quiet, "steps", "steps/s");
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

  const ReconstructSettings settings{.scan = args.scan,
                                     .layout = scan->info().layout,
                                     .frames = args.frames,
                                     .semantics = args.semantics,
                                     .classes = args.classes,
                                     .colors = parse_color_mode(args.color),
                                     .crf_confusion = args.crf_options.confusion_source(),
                                     .depth_weight_origin = depth_weight.origin};
  const ReconstructReport report(settings, options, result);
  write_meshes(folder.staging(), args, options, report, result);
  // A W^D fit ran before the first frame: its own entry, not setup's.
  result.timings.add("setup", command_clock.ms_until(result.since_first_frame.started()) - depth_weight.fit_ms);
  if (depth_weight.fit_ms > 0.0) result.timings.add("fit_depth_weight", depth_weight.fit_ms);
  if (args.preview) {
    const auto timed = result.timings.scope("preview");
    write_mesh_preview(context, result.mesh, folder.staged("preview.png"));
  }
  write_file_atomically(folder.staged("report.json"), report.report(context).dump(2) + "\n");
  if (!folder.publish([&] { return stop.load(); })) {
    std::fprintf(stderr, "semfuse reconstruct: interrupted; nothing written to %s\n", out_dir.string().c_str());
    return 130;
  }

  for (const std::string& warning : result.warnings) std::fprintf(stderr, "semfuse: warning: %s\n", warning.c_str());
  if (!args.quiet) {
    std::fprintf(stderr, "semfuse: %zu frames fused (%zu skipped), %zu vertices, %zu triangles -> %s, %s\n",
                 result.frames_integrated, result.frames_skipped, result.mesh.vertex_count(),
                 result.mesh.triangle_count(), (out_dir / "mesh.ply").string().c_str(),
                 (out_dir / "mesh.glb").string().c_str());
  }
  return exit_status_after_validation(context, 0);
}

}  // namespace

void add_reconstruct_command(CommandLine& semfuse) {
  auto args = std::make_shared<ReconstructArgs>();
  // "setup" counts from the program's start, reading the options included.
  auto command_clock = std::make_shared<engine::Stopwatch>();
  CLI::App& cmd = semfuse.add_command("reconstruct", "fuse a scan's RGB-D frames and write a mesh", kAbout,
                                      [args, command_clock] { return reconstruct(*args, *command_clock); });
  cmd.footer("Environment: SEMFUSE_DEVICE=<index|name> picks the Vulkan device.");
  declare_options(cmd, *args);
}

}  // namespace semfuse::host
