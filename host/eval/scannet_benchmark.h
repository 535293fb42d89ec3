#pragma once
// ScanNet's 3D semantic label benchmark for one scene: the per-vertex file
// the benchmark server takes (<scene>.txt, one nyu40 id per line, one line
// per vertex of <scene>_vh_clean_2.ply, in vertex order) and the confusion
// evaluate_semantic_label.py accumulates from it and the ground truth
// (scores in semantic_confusion.h).

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "host/eval/semantic_confusion.h"

namespace semfuse::host {

// Writes the benchmark's prediction file atomically.
void write_benchmark_labels(const std::filesystem::path& path, std::span<const uint16_t> labels);
// Reads one back (one whole number per line, as numpy's loadtxt would);
// throws ScanError naming the file and line.
std::vector<uint16_t> read_benchmark_labels(const std::filesystem::path& path);

// Adds every vertex to `confusion` as the script does: ground truth that is
// not a scored class is skipped, any other prediction is "unknown". Throws
// std::invalid_argument when the two lists differ in length (the script's
// "number of predicted values does not match number of vertices").
void accumulate_vertex_labels(SemanticConfusion& confusion, std::span<const uint16_t> ground_truth,
                              std::span<const uint16_t> predicted);

}  // namespace semfuse::host
