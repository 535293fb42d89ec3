// semfuse-segmenter-score: a 2D semantics source (any --semantics value)
// scored against a scan's own label-filt images, the way the simulated
// segmenter scores itself: per-class IoU, mIoU and pixel accuracy over the
// run's classes, plus the error rate by depth band and the time per frame.
// docs/segmenters.md quotes its output.
#include <algorithm>
#include <numeric>
#include <cstdio>
#include <exception>
#include <iterator>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/util/stopwatch.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/label_classes.h"
#include "host/segmenters/segmentation_score.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/segmenters/simulated_network.h"
#include "host/segmenters/simulated_segmenter.h"

namespace fs = std::filesystem;
using namespace semfuse::host;

namespace {

void set_option(SimulatedSegmenterOptions& o, const std::string& setting) {
  const size_t eq = setting.find('=');
  if (eq == std::string::npos) throw std::invalid_argument("--set expects NAME=VALUE, not " + setting);
  const std::string name = setting.substr(0, eq);
  const double value = std::stod(setting.substr(eq + 1));
  double* fields[] = {&o.object_error_scale, &o.bleed_pixels, &o.bleed_share, &o.edge_step, &o.cell_pixels,
                      &o.near_error, &o.mid_error, &o.far_error, &o.near_full, &o.near_depth, &o.far_depth,
                      &o.far_full, &o.blobs_per_frame, &o.blob_radius, &o.peak_min, &o.peak_max};
  const char* names[] = {"object_error_scale", "bleed_pixels", "bleed_share", "edge_step", "cell_pixels",
                         "near_error", "mid_error", "far_error", "near_full", "near_depth", "far_depth",
                         "far_full", "blobs_per_frame", "blob_radius", "peak_min", "peak_max"};
  for (size_t i = 0; i < std::size(names); ++i) {
    if (name == names[i]) {
      *fields[i] = value;
      return;
    }
  }
  if (name == "object_hold_frames") {
    o.object_hold_frames = static_cast<uint32_t>(value);
    return;
  }
  throw std::invalid_argument("--set: no simulated segmenter option " + name);
}

void set_option(SimulatedNetworkOptions& o, const std::string& setting) {
  const size_t eq = setting.find('=');
  if (eq == std::string::npos) throw std::invalid_argument("--set expects NAME=VALUE, not " + setting);
  const std::string name = setting.substr(0, eq);
  const double value = std::stod(setting.substr(eq + 1));
  double* fields[] = {&o.object_error_scale, &o.systematic_share, &o.direction_bin_degrees, &o.distance_bin_ratio,
                      &o.partial_share, &o.chunk_size, &o.object_near_error, &o.object_far_error, &o.cell_size, &o.near_error,
                      &o.mid_error, &o.far_error, &o.near_full, &o.near_depth, &o.far_depth, &o.far_full,
                      &o.bleed_pixels, &o.bleed_share, &o.edge_step, &o.crease_degrees, &o.peak_min, &o.peak_max};
  const char* names[] = {"object_error_scale", "systematic_share", "direction_bin_degrees", "distance_bin_ratio",
                         "partial_share", "chunk_size", "object_near_error", "object_far_error", "cell_size", "near_error",
                         "mid_error", "far_error", "near_full", "near_depth", "far_depth", "far_full",
                         "bleed_pixels", "bleed_share", "edge_step", "crease_degrees", "peak_min", "peak_max"};
  for (size_t i = 0; i < std::size(names); ++i) {
    if (name == names[i]) {
      *fields[i] = value;
      return;
    }
  }
  throw std::invalid_argument("--set: no simulated network option " + name);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::fprintf(argc < 2 ? stderr : stdout,
                 "usage: semfuse-segmenter-score SCAN [--semantics SPEC] [--classes SET] [--frames START:END:STEP]\n"
                 "                               [--set NAME=VALUE]... [--confusion-out FILE]\n"
                 "Scores a 2D semantics source (default: simulated) against SCAN's label-filt images.\n"
                 "SPEC: %s\n"
                 "--set changes one of a simulated source's options (SimulatedNetworkOptions for simulated,\n"
                 "SimulatedSegmenterOptions for simulated-independent, e.g. --set near_error=0.3), for tuning.\n"
                 "--confusion-out writes the pixel counts of (true, predicted) class pairs as a confusion file\n"
                 "(`true_id predicted_id count` lines, ClassSet ids), which simulated:SEED:FILE reads.\n",
                 kSemanticsSpecHelp);
    return argc < 2 ? 2 : 0;
  }
  try {
    const fs::path scan_path = argv[1];
    std::string spec = "simulated", class_spec = "scannet20", frames = "", confusion_out = "";
    std::vector<std::string> settings;
    for (int i = 2; i + 1 < argc; i += 2) {
      const std::string option = argv[i];
      if (option == "--semantics") spec = argv[i + 1];
      else if (option == "--classes") class_spec = argv[i + 1];
      else if (option == "--frames") frames = argv[i + 1];
      else if (option == "--set") settings.push_back(argv[i + 1]);
      else if (option == "--confusion-out") confusion_out = argv[i + 1];
      else throw std::invalid_argument("unknown option " + option);
    }
    const auto scan = open_scan(scan_path);
    const ClassSet classes = ClassSet::parse(class_spec);
    const auto map = find_scannet_label_map(scan_path);
    if (!map) throw ScanError(scan_path.string() + ": no " + kScanNetLabelMapName + " to read the labels with");
    std::unique_ptr<Segmenter> segmenter = make_segmenter(spec, scan->info(), classes, &*map);
    if (!settings.empty()) {
      if (auto* network = dynamic_cast<SimulatedNetworkSegmenter*>(segmenter.get())) {
        SimulatedNetworkOptions o = network->options();
        for (const std::string& setting : settings) set_option(o, setting);
        segmenter = std::make_unique<SimulatedNetworkSegmenter>(*map, classes, o);
      } else if (auto* simulated = dynamic_cast<SimulatedSegmenter*>(segmenter.get())) {
        SimulatedSegmenterOptions o = simulated->options();
        for (const std::string& setting : settings) set_option(o, setting);
        segmenter = std::make_unique<SimulatedSegmenter>(*map, classes, o);
      } else {
        throw std::invalid_argument("--set applies to the simulated sources only");
      }
    }
    const LabelClassTable table = LabelClassTable::from_scannet_ids(*map, classes);
    SegmentationScore score(classes);
    constexpr int kBands = 7;  // 0-0.5, 0.5-1, 1-2, 2-3, 3-4, 4-5, 5+ m
    const double band_edges[kBands] = {0.5, 1, 2, 3, 4, 5, 1e9};
    std::vector<uint64_t> band_pixels(kBands, 0), band_wrong(kBands, 0);
    double segment_ms = 0;
    std::vector<uint64_t> confusion(classes.size() * classes.size(), 0);  // true-major
    const FrameSelection selection = frames.empty() ? FrameSelection{} : FrameSelection::parse(frames);
    for (size_t position : selection.positions(scan->info().frame_count)) {
      const Frame frame = scan->read_frame(position);
      if (frame.labels.empty()) continue;
      const semfuse::engine::Stopwatch clock;
      ClassConfidences c = segmenter->segment(frame, position);
      segment_ms += clock.elapsed_ms();
      const std::vector<int16_t> truth = table.classes_of(frame.labels, "label-filt/" + std::to_string(frame.index));
      score.add(c, truth, frame.label_width, frame.label_height);
      // Errors by depth, at depth resolution.
      const ClassConfidences at_depth = confidences_at_depth(std::move(c), frame.width, frame.height);
      const std::vector<uint32_t> cols = nearest_samples(frame.width, frame.label_width);
      const std::vector<uint32_t> rows = nearest_samples(frame.height, frame.label_height);
      for (uint32_t v = 0; v < frame.height; ++v) {
        for (uint32_t u = 0; u < frame.width; ++u) {
          const size_t p = static_cast<size_t>(v) * frame.width + u;
          const int16_t t = truth[static_cast<size_t>(rows[v]) * frame.label_width + cols[u]];
          if (t < 0 || frame.depth[p] == 0) continue;
          const double z = frame.depth[p] * frame.depth_unit;
          int b = 0;
          while (z >= band_edges[b]) ++b;
          ++band_pixels[b];
          const std::optional<uint32_t> predicted = argmax_class(at_depth, p);
          band_wrong[b] += predicted != std::optional<uint32_t>(static_cast<uint32_t>(t));
          if (predicted) ++confusion[static_cast<size_t>(t) * classes.size() + *predicted];
        }
      }
    }
    const SegmentationStats s = score.stats();
    std::printf("%s on %s: %zu frames, %.1f ms per frame\n", segmenter->describe().c_str(), scan_path.string().c_str(),
                s.frames, s.frames ? segment_ms / s.frames : 0.0);
    for (const ClassScore& c : s.classes) {
      if (c.iou) std::printf("  %-16s IoU %5.1f%%\n", c.name.c_str(), 100 * *c.iou);
    }
    std::printf("mIoU %.1f%%, pixel accuracy %.1f%%\nerror rate by depth (pixels with depth):", 100 * s.mean_iou,
                100 * s.pixel_accuracy());
    const char* names[kBands] = {"<0.5", "0.5-1", "1-2", "2-3", "3-4", "4-5", ">5"};
    for (int b = 0; b < kBands; ++b) {
      if (band_pixels[b]) {
        std::printf(" %s m %.0f%% (%.1f%% of pixels)", names[b], 100.0 * band_wrong[b] / band_pixels[b],
                    100.0 * band_pixels[b] / std::max<uint64_t>(1, std::accumulate(band_pixels.begin(), band_pixels.end(), uint64_t{0})));
      }
    }
    std::printf("\n");
    if (!confusion_out.empty()) {
      std::FILE* f = std::fopen(confusion_out.c_str(), "w");
      if (!f) throw std::runtime_error("cannot write " + confusion_out);
      std::fprintf(f, "# %s on %s: pixels with depth, true_id predicted_id count\n", segmenter->describe().c_str(),
                   scan_path.string().c_str());
      for (size_t t = 0; t < classes.size(); ++t) {
        for (size_t k = 0; k < classes.size(); ++k) {
          const uint64_t count = confusion[t * classes.size() + k];
          if (count) std::fprintf(f, "%u %u %llu\n", unsigned{classes[t].id}, unsigned{classes[k].id}, static_cast<unsigned long long>(count));
        }
      }
      std::fclose(f);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-segmenter-score: %s\n", e.what());
    return 1;
  }
}
