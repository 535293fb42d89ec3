#pragma once
// reconstruct's `--depth-weight`: the W^D curve a run weighs its 2D source
// with (seed 002, section 5.1), given as
//   C0,..,C4[@LO:HI]  the polynomial itself (what fit-depth-weight prints);
//   fit               fitted for the run's source on this scan's own 2D
//                     ground truth, before fusion (every 5th selected frame);
//   FILE.json         a fit that `semfuse fit-depth-weight --json` wrote,
//                     e.g. on held-out scans;
//   (empty)           the default, shaped like the paper's Fig. 4.

#include <atomic>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "host/scan/scan_source.h"
#include "host/semantics/class_set.h"
#include "host/semantics/reliability.h"

namespace semfuse::host {

// Checks the option's form (for the command line's validator): throws
// std::invalid_argument for text that is none of the forms above.
void check_depth_weight_option(const std::string& text);

struct DepthWeightChoice {
  DepthAccuracyCurve curve = DepthAccuracyCurve::paper_like();
  // How the curve was chosen, for report.json: {"from": "default" |
  // "option" | "fit" | "file", ...}; a fit adds its frames and table.
  nlohmann::json origin;
  double fit_ms = 0.0;  // the fit's time, when fitted here
};

struct DepthWeightRequest {
  std::string option;     // --depth-weight as given
  std::string scan_path;  // SCAN, for messages and the label map
  std::string semantics;  // --semantics SPEC, the source to fit
  bool quiet = false;     // no progress line for the fit
};

// The curve the option asks for. A fit runs a second instance of the
// run's source over `positions` of `scan` (and leaves the scan reading
// labels); nullopt when `stop` was set during it. Throws ScanError for a
// scan without 2D ground truth or a bad file, std::invalid_argument for a
// bad option.
std::optional<DepthWeightChoice> choose_depth_weight(const DepthWeightRequest& request, ScanSource& scan,
                                                     const ClassSet& classes, const std::vector<size_t>& positions,
                                                     const std::atomic<bool>& stop);

}  // namespace semfuse::host
