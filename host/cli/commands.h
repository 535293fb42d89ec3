#pragma once
// The semfuse commands, each declared on the program's CommandLine
// (host/cli/command_line.h) with its options and the work it does with
// them, and the program that has them all.

#include <string>

#include "host/cli/command_line.h"

namespace semfuse::host {

// semfuse info SCAN [--json]: layout, frames, sizes, intrinsics, invalid poses, labels.
void add_info_command(CommandLine& semfuse);
// semfuse reconstruct SCAN -o OUT: fuse a scan and write its mesh, labelled with --semantics.
void add_reconstruct_command(CommandLine& semfuse);
// semfuse synth --out DIR: a synthetic ScanNet-style scan with exact ground truth.
void add_synth_command(CommandLine& semfuse);
// semfuse render-labels OUT SCAN -o DIR: a labelled mesh rendered into the scan's cameras.
void add_render_labels_command(CommandLine& semfuse);
// semfuse fit-depth-weight SCAN --semantics SPEC: W^D fitted from 2D ground truth.
void add_fit_depth_weight_command(CommandLine& semfuse);
// semfuse eval OUT --gt SCAN: ScanNet-protocol and voxelised semantic scores of OUT/mesh.ply.
void add_eval_command(CommandLine& semfuse);
// semfuse crf IN -o OUT: the fully connected CRF on a labelled output folder.
void add_crf_command(CommandLine& semfuse);

// Declares `--max-memory SIZE` on `command` (reconstruct and crf): the
// run's memory budget, device and host together (host/runtime/memory_budget.h).
void add_max_memory_option(CLI::App& command, std::string& size);

// `semfuse ARGS...`: every command on one CommandLine, run on argv (see
// CommandLine::run); a command's errors other than usage errors pass through.
int run_semfuse(int argc, char** argv);

}  // namespace semfuse::host
