#include "host/cli/depth_weight_option.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include "engine/util/stopwatch.h"
#include "host/cli/command_line.h"
#include "host/cli/progress.h"
#include "host/segmenters/depth_accuracy.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/semantics/depth_weight_file.h"

namespace semfuse::host {
namespace {

bool names_a_file(const std::string& text) {
  return text.size() > 5 && text.compare(text.size() - 5, 5, ".json") == 0;
}

}  // namespace

void check_depth_weight_option(const std::string& text) {
  if (text == "fit" || names_a_file(text)) return;
  DepthAccuracyCurve::parse(text);
}

std::optional<DepthWeightChoice> choose_depth_weight(const DepthWeightRequest& request, ScanSource& scan,
                                                     const ClassSet& classes, const std::vector<size_t>& positions,
                                                     const std::atomic<bool>& stop) {
  DepthWeightChoice choice;
  const std::string& option = request.option;
  if (option.empty()) {
    choice.origin = {{"from", "default"}};
    return choice;
  }
  if (names_a_file(option)) {
    const DepthWeightFile file = read_depth_weight_file(option);
    choice.curve = file.curve;
    choice.origin = {{"from", "file"},
                     {"file", std::filesystem::absolute(option).string()},
                     {"semantics", file.semantics},
                     {"source", file.source}};
    if (file.semantics != request.semantics) {
      std::fprintf(stderr, "semfuse: warning: %s was fitted for --semantics %s; this run uses %s\n", option.c_str(),
                   file.semantics.c_str(), request.semantics.c_str());
    }
    return choice;
  }
  if (option != "fit") {
    choice.curve = DepthAccuracyCurve::parse(option);
    choice.origin = {{"from", "option"}};
    return choice;
  }

  const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(request.scan_path);
  if (!scan.info().has_labels || !label_map) {
    throw ScanError(request.scan_path +
                    ": --depth-weight fit needs the scan's 2D label images and its label map "
                    "(scannetv2-labels.combined.tsv); fit on scans that have them with `semfuse fit-depth-weight "
                    "--json FILE.json` and pass --depth-weight FILE.json");
  }
  // A second instance: the run's own keeps its 2D scores to the frames it fuses.
  const std::unique_ptr<Segmenter> segmenter =
      usage_checked([&] { return make_segmenter(request.semantics, scan.info(), classes, &*label_map); });
  scan.set_read_annotations(true, segmenter->annotations_read().instances);
  const engine::Stopwatch clock;
  Progress progress("fitting W^D", request.quiet);
  DepthAccuracyOptions options;
  options.progress = [&](size_t done, size_t total) { progress.update(done, total); };
  options.stop = &stop;
  const std::optional<DepthAccuracy> accuracy =
      measure_depth_accuracy(scan, request.scan_path, *label_map, classes, *segmenter, positions, options);
  if (!accuracy) return std::nullopt;
  progress.finish();
  try {
    choice.curve = accuracy->fit();
  } catch (const std::invalid_argument& e) {
    throw ScanError(request.scan_path + ": --depth-weight fit: " + e.what() + " (too few labelled pixels with depth)");
  }
  choice.fit_ms = clock.elapsed_ms();
  nlohmann::json bins = nlohmann::json::array();
  for (const DepthAccuracy::Bin& b : accuracy->bins()) {
    bins.push_back({{"depth", b.depth}, {"accuracy", b.accuracy}, {"pixels", b.pixels}});
  }
  choice.origin = {{"from", "fit"}, {"frames", accuracy->frames}, {"every", options.every}, {"bins", bins}};
  return choice;
}

}  // namespace semfuse::host
