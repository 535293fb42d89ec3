// semfuse fit-depth-weight SCAN --semantics SPEC: fits the W^D polynomial
// (seed 002, Fig. 4) from a scan with 2D ground truth: the accuracy of the
// 2D source's argmax per depth bin, a 4th-degree least-squares fit weighted
// by each bin's pixel count. Prints the coefficients for --depth-weight.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/cli/commands.h"
#include "host/cli/interrupt.h"
#include "host/cli/progress.h"
#include "host/runtime/atomic_file.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/label_classes.h"
#include "host/segmenters/segmenter.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/semantics/class_set.h"
#include "host/semantics/reliability.h"

namespace semfuse::host {
namespace {

constexpr const char* kAbout = R"(Measures how often the 2D source SPEC labels a pixel right, per depth bin,
against SCAN's 2D ground truth (label-filt images and the label map), and
fits the 4th-degree polynomial W^D(depth) of seed 002 to it, weighted by the
pixels in each bin. Prints the accuracy table and the coefficients, to pass
as `semfuse reconstruct --depth-weight C0,C1,C2,C3,C4`.)";

struct FitArgs {
  std::string scan, semantics, classes = "scannet20", json;
  size_t every = 5;
  double bin = 0.25;
  bool quiet = false;
};

int fit_depth_weight(const FitArgs& args) {
  const std::filesystem::path scan_path = args.scan;
  const std::string& semantics = args.semantics;
  const double bin_m = args.bin;
  const size_t stride = args.every;

  const ClassSet classes = ClassSet::parse(args.classes);
  const std::unique_ptr<ScanSource> scan = open_scan(scan_path);
  const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(scan_path);
  if (!scan->info().has_labels || !label_map) {
    throw ScanError(scan_path.string() + ": needs 2D label images and a label map (scannetv2-labels.combined.tsv)");
  }
  const std::unique_ptr<Segmenter> segmenter =
      usage_checked([&] { return make_segmenter(semantics, scan->info(), classes, &*label_map); });
  const LabelClassTable table = LabelClassTable::from_scannet_ids(*label_map, classes);

  const size_t bins = static_cast<size_t>(8.0 / bin_m) + 1;
  std::vector<double> correct(bins, 0.0), total(bins, 0.0);
  const std::atomic<bool>& stop = install_interrupt_handler();
  Progress progress("scoring", args.quiet);
  const size_t frames = scan->info().frame_count;
  for (size_t pos = 0; pos < frames; pos += stride) {
    if (stop.load()) return 130;
    const Frame frame = scan->read_frame(pos);
    progress.update(pos / stride + 1, (frames + stride - 1) / stride);
    if (frame.labels.empty()) continue;
    const ClassConfidences conf = confidences_at_depth(segmenter->segment(frame, pos), frame.width, frame.height);
    const std::vector<int16_t> truth =
        table.classes_of(frame.labels, scan_path.string() + " frame " + std::to_string(frame.index));
    const std::vector<uint32_t> lu = nearest_samples(frame.width, frame.label_width);
    const std::vector<uint32_t> lv = nearest_samples(frame.height, frame.label_height);
    for (uint32_t v = 0; v < frame.height; ++v) {
      for (uint32_t u = 0; u < frame.width; ++u) {
        const size_t p = static_cast<size_t>(v) * frame.width + u;
        const int16_t t = truth[static_cast<size_t>(lv[v]) * frame.label_width + lu[u]];
        if (t == LabelClassTable::kNoClass || frame.depth[p] == 0) continue;
        const double d = frame.depth[p] * frame.depth_unit;
        const size_t b = std::min(bins - 1, static_cast<size_t>(d / bin_m));
        const auto predicted = argmax_class(conf, p);
        total[b] += 1.0;
        if (predicted && static_cast<int16_t>(*predicted) == t) correct[b] += 1.0;
      }
    }
  }
  progress.finish();

  std::vector<double> depths, accuracies, weights;
  nlohmann::json rows = nlohmann::json::array();
  std::printf("%10s %10s %12s\n", "depth m", "accuracy", "pixels");
  for (size_t b = 0; b < bins; ++b) {
    if (total[b] < 100) continue;  // too few pixels to say anything
    const double centre = (b + 0.5) * bin_m, acc = correct[b] / total[b];
    depths.push_back(centre);
    accuracies.push_back(acc);
    weights.push_back(total[b]);
    rows.push_back({{"depth", centre}, {"accuracy", acc}, {"pixels", total[b]}});
    std::printf("%10.2f %10.3f %12.0f\n", centre, acc, total[b]);
  }
  DepthAccuracyCurve curve;
  try {
    curve = DepthAccuracyCurve::fit(depths, accuracies, weights);
  } catch (const std::invalid_argument& e) {
    throw ScanError(scan_path.string() + ": " + e.what() + " (too few labelled pixels with depth)");
  }
  std::printf("W^D coefficients (c0..c4, metres): %s\n", curve.to_string().c_str());
  std::printf("use: semfuse reconstruct ... --semantics %s --depth-weight %s\n", semantics.c_str(),
              curve.to_string().c_str());
  if (!args.json.empty()) {
    const nlohmann::json out = {{"scan", std::filesystem::absolute(scan_path).string()},
                                {"semantics", semantics},
                                {"source", segmenter->describe()},
                                {"bins", rows},
                                {"coefficients", curve.coefficients},
                                {"depth_range", {curve.depth_lo, curve.depth_hi}},
                                {"depth_weight", curve.to_string()}};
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
