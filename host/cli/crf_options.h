#pragma once
// The CRF's command-line options, which `semfuse reconstruct --crf` and
// `semfuse crf` share: declared once here, turned into engine::CrfParams by
// host/crf/crf_setup.h.

#include <CLI/CLI.hpp>
#include <string>

#include "engine/crf/crf_params.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

struct CrfOptions {
  std::string confusion;  // --crf-confusion FILE; empty: the identity
  std::string settings;   // --crf-set K=V,..., each checked while parsing
  bool no_floor_prior = false;

  // The parameters for a run over `classes`; throws ScanError for a bad
  // confusion file, UsageError for settings the classes rule out.
  engine::CrfParams params_for(const ClassSet& classes) const;
  // What the reports name as the semantic kernel's confusion matrix.
  std::string confusion_source() const { return confusion.empty() ? "identity" : confusion; }
};

// Declares --crf-confusion, --crf-set and --no-floor-prior on `command`.
void add_crf_options(CLI::App& command, CrfOptions& options);

}  // namespace semfuse::host
