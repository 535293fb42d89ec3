#include "host/cli/commands.h"

#include <string>

#include "host/version.h"

namespace semfuse::host {

void add_max_memory_option(CLI::App& command, std::string& size) {
  command
      .add_option("--max-memory", size,
                  "memory budget for the run's data, device and host together: the volume, the frames in flight, "
                  "the CRF; e.g. 2G or 512M (default: 3/4 of the device's memory; on a CPU device such as lavapipe, "
                  "3/4 of the host's)")
      ->type_name("SIZE")
      ->check(parsed_by(parse_memory_size));
}

int run_semfuse(int argc, char** argv) {
  CommandLine semfuse("semfuse", "RGB-D scans in, labelled meshes out, on any Vulkan device.");
  semfuse.app().set_version_flag("--version", std::string("semfuse ") + kVersion, "the version");
  semfuse.app().footer("Run `semfuse COMMAND --help` for a command's options.");
  add_info_command(semfuse);
  add_reconstruct_command(semfuse);
  add_synth_command(semfuse);
  add_render_labels_command(semfuse);
  add_fit_depth_weight_command(semfuse);
  add_eval_command(semfuse);
  add_crf_command(semfuse);
  return semfuse.run(argc, argv);
}

}  // namespace semfuse::host
