#pragma once
// The semfuse subcommands. Each returns the process exit code and prints
// its own --help.

namespace semfuse::host {

int reconstruct_command(int argc, char** argv);
// semfuse info SCAN [--json]: layout, frames, sizes, intrinsics, invalid poses, labels.
int info_command(int argc, char** argv);
int synth_command(int argc, char** argv);
int render_labels_command(int argc, char** argv);
int fit_depth_weight_command(int argc, char** argv);
// semfuse eval OUT --gt SCAN: ScanNet-protocol and voxelised semantic scores of OUT/mesh.ply.
int eval_command(int argc, char** argv);
// semfuse crf IN -o OUT: the fully connected CRF on a labelled output folder.
int crf_command(int argc, char** argv);

}  // namespace semfuse::host
