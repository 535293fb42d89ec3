// semfuse fit-depth-weight SCAN --semantics SPEC: fits the W^D polynomial
// (seed 002, Fig. 4) from a scan with 2D ground truth: the accuracy of the
// 2D source's argmax per depth bin, a 4th-degree least-squares fit weighted
// by each bin's pixel count. Prints the coefficients for --depth-weight.
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/cli/args.h"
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

constexpr const char* kUsage = R"(usage: semfuse fit-depth-weight SCAN --semantics SPEC [options]

Measures how often the 2D source SPEC labels a pixel right, per depth bin,
against SCAN's 2D ground truth (label-filt images and the label map), and
fits the 4th-degree polynomial W^D(depth) of seed 002 to it, weighted by the
pixels in each bin. Prints the accuracy table and the coefficients, to pass
as `semfuse reconstruct --depth-weight C0,C1,C2,C3,C4`.

options:
  --semantics SPEC   the 2D source (as for reconstruct)
  --classes SET      scannet20 (default), nyu40 or a file
  --every K          use every K-th frame (default 5)
  --bin M            depth bin width in metres (default 0.25)
  --json FILE        also write the table and the fit as JSON
  --quiet            no progress output
  -h, --help         this help
)";

}  // namespace

int fit_depth_weight_command(int argc, char** argv) {
  std::string semantics, classes_spec = "scannet20", every = "5", bin = "0.25", json_path;
  bool quiet = false, help = false;
  ArgParser args("semfuse fit-depth-weight");
  args.option("--semantics", &semantics);
  args.option("--classes", &classes_spec);
  args.option("--every", &every);
  args.option("--bin", &bin);
  args.option("--json", &json_path);
  args.flag("--quiet", &quiet);
  args.flag("--help", &help);
  args.parse(argc, argv, 2);
  if (help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("semfuse fit-depth-weight: expected one SCAN (see --help)");
  if (semantics.empty()) throw UsageError("semfuse fit-depth-weight: --semantics SPEC is required");
  const double stride_value = parse_number("--every", every), bin_m = parse_number("--bin", bin);
  if (stride_value < 1) throw UsageError("semfuse fit-depth-weight: --every must be at least 1");
  if (bin_m < 0.01 || bin_m > 2.0) throw UsageError("semfuse fit-depth-weight: --bin must be 0.01 .. 2 m");
  const std::filesystem::path scan_path = args.positionals()[0];

  const ClassSet classes = ClassSet::parse(classes_spec);
  const std::unique_ptr<ScanSource> scan = open_scan(scan_path);
  const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(scan_path);
  if (!scan->info().has_labels || !label_map) {
    throw ScanError(scan_path.string() + ": needs 2D label images and a label map (scannetv2-labels.combined.tsv)");
  }
  std::unique_ptr<Segmenter> segmenter;
  try {
    segmenter = make_segmenter(semantics, scan->info(), classes, &*label_map);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("semfuse fit-depth-weight: ") + e.what());
  }
  const LabelClassTable table = LabelClassTable::from_scannet_ids(*label_map, classes);

  const size_t stride = static_cast<size_t>(stride_value);
  const size_t bins = static_cast<size_t>(8.0 / bin_m) + 1;
  std::vector<double> correct(bins, 0.0), total(bins, 0.0);
  const std::atomic<bool>& stop = install_interrupt_handler();
  Progress progress("scoring", quiet);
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
  if (!json_path.empty()) {
    const nlohmann::json out = {{"scan", std::filesystem::absolute(scan_path).string()},
                                {"semantics", semantics},
                                {"source", segmenter->describe()},
                                {"bins", rows},
                                {"coefficients", curve.coefficients},
                                {"depth_range", {curve.depth_lo, curve.depth_hi}},
                                {"depth_weight", curve.to_string()}};
    write_file_atomically(json_path, out.dump(2) + "\n");
  }
  return 0;
}

}  // namespace semfuse::host
