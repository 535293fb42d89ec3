#pragma once
// W^D files: a depth-accuracy fit kept for other scans, as `semfuse
// fit-depth-weight --json` writes it (host/segmenters/depth_accuracy.h) and
// `reconstruct --depth-weight FILE.json` reads it. The reader needs only
// "coefficients" (5 finite numbers), "depth_range" ([lo, hi] metres) and
// "semantics" (the SPEC that was measured); the table and the scan it came
// from ride along for people.

#include <filesystem>
#include <string>

#include "host/semantics/reliability.h"

namespace semfuse::host {

struct DepthWeightFile {
  DepthAccuracyCurve curve;
  std::string semantics;  // the --semantics SPEC that was measured
  std::string source;     // its describe(), when the file has it
};

// Throws ScanError naming the file and what is wrong with it.
DepthWeightFile read_depth_weight_file(const std::filesystem::path& path);

}  // namespace semfuse::host
