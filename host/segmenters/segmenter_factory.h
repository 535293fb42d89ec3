#pragma once
// The `--semantics SPEC` values and the segmenter each one makes:
//
//   npy:DIR, npy-logits:DIR, png:DIR     files a user's network wrote (file_segmenters.h)
//   labels                               2D ground truth one-hot (ground_truth_segmenter.h)
//   simulated[:SEED[:CONFUSION_FILE]]    a simulated network erring per object and 3D region
//                                        (simulated_network.h), seed 1 by default
//   simulated-independent[:SEED[:FILE]]  the simulated segmenter erring afresh per frame
//                                        (simulated_segmenter.h), seed 1 by default
//   onnx:MODEL.onnx                      an ONNX network in the sidecar (onnx_segmenter.h)
//
// `labels` and the simulated sources need the scan's label-filt images and its label
// map (ScanNet label id -> nyu40).

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "host/scan/scan_source.h"
#include "host/scan/scannet_label_map.h"
#include "host/segmenters/segmenter.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

// What --help prints about the accepted values.
extern const char* const kSemanticsSpecHelp;

// Throws std::invalid_argument for a malformed or unknown spec (the message
// lists the accepted ones) and ScanError for input that is missing or bad:
// a folder that does not exist, a scan without label images, no label map,
// an unreadable confusion file.
std::unique_ptr<Segmenter> make_segmenter(const std::string& spec, const ScanInfo& scan, const ClassSet& classes,
                                          const ScanNetLabelMap* label_map);

// The scan's label map: scannetv2-labels.combined.tsv in the scan's folder
// (the folder itself, or the one holding a .sens file), its parent or its
// grandparent, where ScanNet's release keeps it (find_scannet_ground_truth). Nothing when there is none;
// ScanError when one is found but cannot be read.
std::optional<ScanNetLabelMap> find_scannet_label_map(const std::filesystem::path& scan_path);

}  // namespace semfuse::host
