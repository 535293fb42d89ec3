// semfuse: RGB-D scans in, labelled meshes out, on any Vulkan device.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "engine/vk/error.h"
#include "host/cli/args.h"
#include "host/cli/commands.h"
#include "host/runtime/memory_reuse.h"
#include "host/scan/scan_source.h"
#include "host/version.h"

namespace {

constexpr const char* kUsage = R"(usage: semfuse COMMAND [options]

commands:
  info SCAN                 what a scan holds: layout, frames, sizes, intrinsics, labels
  reconstruct SCAN -o OUT   fuse a scan's RGB-D frames and write a mesh
  synth --out DIR           write a synthetic ScanNet-style scan with exact ground truth
  render-labels OUT SCAN -o DIR  render a labelled mesh into the scan's cameras, score the 2D labels
  fit-depth-weight SCAN --semantics SPEC  fit the depth-accuracy weight W^D from 2D ground truth
  eval OUT --gt SCAN        score OUT/mesh.ply's labels against SCAN's ground truth (ScanNet protocol)
  crf IN -o OUT             refine a labelled output folder with the fully connected CRF (GPU)

Run `semfuse COMMAND --help` for a command's options.
)";

}  // namespace

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("semfuse %s\n", semfuse::host::kVersion);
    return 0;
  }
  const std::string command = argv[1];
  try {
    if (command == "info") return semfuse::host::info_command(argc, argv);
    if (command == "reconstruct") return semfuse::host::reconstruct_command(argc, argv);
    if (command == "synth") return semfuse::host::synth_command(argc, argv);
    if (command == "render-labels") return semfuse::host::render_labels_command(argc, argv);
    if (command == "fit-depth-weight") return semfuse::host::fit_depth_weight_command(argc, argv);
    if (command == "eval") return semfuse::host::eval_command(argc, argv);
    if (command == "crf") return semfuse::host::crf_command(argc, argv);
    std::fprintf(stderr, "semfuse: unknown command '%s'\n%s", command.c_str(), kUsage);
    return 2;
  } catch (const semfuse::host::UsageError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const semfuse::host::ScanError& e) {
    std::fprintf(stderr, "semfuse: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse: %s\n", e.what());
    return 1;
  }
}
