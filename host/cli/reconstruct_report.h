#pragma once
// What `semfuse reconstruct` says about a run, built in one place: the
// parameters and the semantic settings, which mesh.glb carries in its
// asset extras, and OUT/report.json, which adds the device, frame counts,
// timings, mesh and volume sizes, peak memory and the CRF's timings.
//
// The extras hold nothing that changes from run to run (the CRF's section
// there has no timings), so the same scan and options give the same .glb.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "host/io/vertex_labels.h"
#include "host/pipeline/reconstruction.h"

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host {

// The run's choices as the command line gave them, where the options hold
// them parsed (or not at all).
struct ReconstructSettings {
  std::filesystem::path scan;
  std::string layout;     // the scan's, as ScanInfo names it
  std::string frames;     // --frames as given; empty: all
  std::string semantics;  // --semantics SPEC; empty: geometry only
  std::string classes;    // --classes as given
  ColorMode colors = ColorMode::classes;
  std::string crf_confusion;  // where the CRF's confusion matrix came from
  nlohmann::json depth_weight_origin;  // how W^D was chosen (host/cli/depth_weight_option.h)
};

class ReconstructReport {
 public:
  // All three must outlive the report; `result` is read when the JSON is
  // built, so timings added until then are in it.
  ReconstructReport(const ReconstructSettings& settings, const ReconstructOptions& options,
                    const ReconstructResult& result)
      : settings_(settings), options_(options), result_(result) {}

  // {"parameters": ..., "semantics": ...}, semantics only with --semantics.
  nlohmann::json glb_extras() const;
  // report.json's content.
  nlohmann::json report(const engine::vk::Context& context) const;

 private:
  nlohmann::json parameters() const;
  nlohmann::json semantics() const;  // with the CRF's section without timings

  const ReconstructSettings& settings_;
  const ReconstructOptions& options_;
  const ReconstructResult& result_;
};

}  // namespace semfuse::host
