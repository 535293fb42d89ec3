#pragma once
// How often a 2D source labels a pixel right, by depth: the measurement
// behind the depth weight W^D (seed 002, section 5.1 and Fig. 4), taken
// against a scan's 2D ground truth (label-filt images through the label
// map), and the W^D files that keep a fit for other scans.
//
// `semfuse fit-depth-weight` measures and writes a file; `reconstruct
// --depth-weight fit` measures on the scan it fuses, `--depth-weight
// FILE.json` reads a file (a fit on held-out scans, which is what an
// honest benchmark uses: a fit on the scored scan sees its ground truth).

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "host/scan/scan_source.h"
#include "host/scan/scannet_label_map.h"
#include "host/semantics/class_set.h"
#include "host/semantics/reliability.h"
#include "host/segmenters/segmenter.h"

namespace semfuse::host {

// Pixel counts per depth bin [k * bin_m, (k + 1) * bin_m), 0 .. 8 m.
struct DepthAccuracy {
  struct Bin {
    double depth = 0.0;     // the bin's centre, metres
    double accuracy = 0.0;  // correct / pixels
    double pixels = 0.0;
  };

  double bin_m = 0.25;
  std::vector<double> correct, total;
  size_t frames = 0;  // frames with a label image that were scored

  // Bins with at least `min_pixels` pixels (fewer say nothing).
  std::vector<Bin> bins(double min_pixels = 100.0) const;
  // The 4th-degree fit, weighted by pixels, over bins(). Throws
  // std::invalid_argument when fewer than 5 bins have pixels.
  DepthAccuracyCurve fit() const;
};

struct DepthAccuracyOptions {
  size_t every = 5;     // score every K-th of the positions
  double bin_m = 0.25;
  std::function<void(size_t, size_t)> progress;  // (done, total)
  const std::atomic<bool>* stop = nullptr;       // checked between frames
};

// Segments every options.every-th frame of `positions` with `segmenter`
// and scores its argmax at each depth pixel that has depth and an annotated
// class. The scan must have label images (and read them: the caller sets
// set_read_annotations). Returns nullopt when *options.stop was set.
// Throws ScanError for unreadable frames or labels.
std::optional<DepthAccuracy> measure_depth_accuracy(ScanSource& scan, const std::string& scan_name,
                                                    const ScanNetLabelMap& label_map, const ClassSet& classes,
                                                    Segmenter& segmenter, const std::vector<size_t>& positions,
                                                    const DepthAccuracyOptions& options);

// What `fit-depth-weight --json` writes (host/semantics/depth_weight_file.h
// reads it back).
nlohmann::json depth_weight_json(const DepthAccuracy& accuracy, const DepthAccuracyCurve& curve,
                                 const std::filesystem::path& scan, const std::string& semantics,
                                 const std::string& source);

}  // namespace semfuse::host
