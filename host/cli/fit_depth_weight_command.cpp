// semfuse fit-depth-weight SCAN --semantics SPEC: fits the W^D polynomial
// (seed 002, Fig. 4) from a scan with 2D ground truth: the accuracy of the
// 2D source's argmax per depth bin, a 4th-degree least-squares fit weighted
// by each bin's pixel count. Prints the coefficients for --depth-weight.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numeric>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/cli/commands.h"
#include "host/cli/interrupt.h"
#include "host/cli/progress.h"
#include "host/runtime/atomic_file.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/depth_accuracy.h"
#include "host/segmenters/segmenter.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/semantics/class_set.h"
#include "host/semantics/reliability.h"

namespace semfuse::host {
namespace {

constexpr const char* kAbout = R"(Measures how often the 2D source SPEC labels a pixel right, per depth bin,
against SCAN's 2D ground truth (label-filt images and the label map), and
fits the 4th-degree polynomial W^D(depth) of seed 002 to it, weighted by the
pixels in each bin. Prints the accuracy table and the fit, to pass as
`semfuse reconstruct --depth-weight C0,C1,C2,C3,C4@LO:HI`, or with --json
writes a file for `--depth-weight FILE.json`.)";

struct FitArgs {
  std::string scan, semantics, classes = "scannet20", json;
  size_t every = 5;
  double bin = 0.25;
  bool quiet = false;
};

int fit_depth_weight(const FitArgs& args) {
  const std::filesystem::path scan_path = args.scan;
  const ClassSet classes = ClassSet::parse(args.classes);
  const std::unique_ptr<ScanSource> scan = open_scan(scan_path);
  const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(scan_path);
  if (!scan->info().has_labels || !label_map) {
    throw ScanError(scan_path.string() + ": needs 2D label images and a label map (scannetv2-labels.combined.tsv)");
  }
  const std::unique_ptr<Segmenter> segmenter =
      usage_checked([&] { return make_segmenter(args.semantics, scan->info(), classes, &*label_map); });
  scan->set_read_annotations(true, segmenter->annotations_read().instances);

  std::vector<size_t> positions(scan->info().frame_count);
  std::iota(positions.begin(), positions.end(), size_t{0});
  Progress progress("scoring", args.quiet);
  DepthAccuracyOptions options;
  options.every = args.every;
  options.bin_m = args.bin;
  options.progress = [&](size_t done, size_t total) { progress.update(done, total); };
  options.stop = &install_interrupt_handler();
  const std::optional<DepthAccuracy> accuracy =
      measure_depth_accuracy(*scan, scan_path.string(), *label_map, classes, *segmenter, positions, options);
  if (!accuracy) return 130;
  progress.finish();

  std::printf("%10s %10s %12s\n", "depth m", "accuracy", "pixels");
  for (const DepthAccuracy::Bin& b : accuracy->bins()) {
    std::printf("%10.2f %10.3f %12.0f\n", b.depth, b.accuracy, b.pixels);
  }
  DepthAccuracyCurve curve;
  try {
    curve = accuracy->fit();
  } catch (const std::invalid_argument& e) {
    throw ScanError(scan_path.string() + ": " + e.what() + " (too few labelled pixels with depth)");
  }
  std::printf("W^D coefficients (c0..c4, metres): %s\n", curve.to_string().c_str());
  std::printf("use: semfuse reconstruct ... --semantics %s --depth-weight %s\n", args.semantics.c_str(),
              args.json.empty() ? curve.to_string().c_str() : args.json.c_str());
  if (!args.json.empty()) {
    const nlohmann::json out = depth_weight_json(*accuracy, curve, scan_path, args.semantics, segmenter->describe());
    write_file_atomically(args.json, out.dump(2) + "\n");
  }
  return 0;
}

}  // namespace

void add_fit_depth_weight_command(CommandLine& semfuse) {
  auto args = std::make_shared<FitArgs>();
  CLI::App& cmd = semfuse.add_command("fit-depth-weight", "fit the depth-accuracy weight W^D from 2D ground truth",
                                      kAbout, [args] { return fit_depth_weight(*args); });
  cmd.add_option("SCAN", args->scan, "a scan with 2D label images and its label map")->required();
  cmd.add_option("--semantics", args->semantics, "the 2D source (as for reconstruct)")->type_name("SPEC")->required();
  cmd.add_option("--classes", args->classes, "scannet20, nyu40 or a file")->type_name("SET");
  cmd.add_option("--every", args->every, "use every K-th frame")->type_name("K")->check(in_range<size_t>(1, 1000000));
  cmd.add_option("--bin", args->bin, "depth bin width in metres")->type_name("M")->check(in_range(0.01, 2.0));
  cmd.add_option("--json", args->json, "also write the table and the fit as JSON")->type_name("FILE");
  cmd.add_flag("--quiet", args->quiet, "no progress output");
}

}  // namespace semfuse::host
