#include "host/cli/crf_options.h"

#include "host/cli/command_line.h"
#include "host/crf/crf_setup.h"

namespace semfuse::host {

engine::CrfParams CrfOptions::params_for(const ClassSet& classes) const {
  return usage_checked([&] { return crf_params_from_options(classes, confusion, settings, no_floor_prior); });
}

void add_crf_options(CLI::App& command, CrfOptions& options) {
  command
      .add_option("--crf-confusion", options.confusion,
                  "the semantic kernel's confusion matrix: an eval.json of `semfuse eval` or `true_id predicted_id "
                  "weight` lines (default: the identity)")
      ->type_name("FILE");
  command
      .add_option("--crf-set", options.settings,
                  "CRF settings: theta_p theta_c theta_n theta_s w_a w_n w_s lambda_r floor_distance iterations "
                  "(defaults 0.1 0.1 0.1 0.3 10 10 3 1.5 0.1 5)")
      ->type_name("K=V,...")
      ->check(parsed_by([](const std::string& settings) {
        engine::CrfParams probe;
        apply_crf_settings(probe, settings);
      }));
  command.add_flag("--no-floor-prior", options.no_floor_prior,
                   "no RANSAC floor plane (default: on when the classes have a floor)");
}

}  // namespace semfuse::host
