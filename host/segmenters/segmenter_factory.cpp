#include "host/segmenters/segmenter_factory.h"

#include <charconv>
#include <chrono>
#include <cstdlib>
#include <stdexcept>

#include "host/scan/scannet_annotations.h"
#include "host/segmenters/file_segmenters.h"
#include "host/segmenters/ground_truth_segmenter.h"
#include "host/segmenters/onnx_segmenter.h"
#include "host/segmenters/simulated_network.h"
#include "host/segmenters/simulated_segmenter.h"

namespace semfuse::host {

namespace fs = std::filesystem;

const char* const kSemanticsSpecHelp =
    "npy:DIR (per-frame probabilities DIR/<frame>.npy), npy-logits:DIR (logits, softmaxed), "
    "png:DIR (per-frame argmax class ids DIR/<frame>.png), labels (the scan's 2D ground truth), "
    "simulated[:SEED[:CONFUSION_FILE]] (a simulated 2D network whose errors belong to the object and the 3D "
    "region, as a trained network's), simulated-independent[:SEED[:CONFUSION_FILE]] (one that errs afresh in "
    "every frame), "
    "onnx:MODEL.onnx (an ONNX network run by the sidecar, MODEL.json its contract)";

namespace {

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// The sidecar's time limits from the environment, for runs on slow machines:
// SEMFUSE_SIDECAR_TIMEOUT (seconds per frame), SEMFUSE_SIDECAR_THREADS.
OnnxSegmenterOptions onnx_segmenter_options_from_env() {
  OnnxSegmenterOptions options;
  if (const char* t = std::getenv("SEMFUSE_SIDECAR_TIMEOUT"); t && *t) {
    char* end = nullptr;
    const double seconds = std::strtod(t, &end);
    if (end == t || *end || !(seconds > 0)) {
      throw std::invalid_argument(std::string("SEMFUSE_SIDECAR_TIMEOUT must be a positive number of seconds, not '") + t + "'");
    }
    options.sidecar.infer_timeout = std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000));
  }
  if (const char* t = std::getenv("SEMFUSE_SIDECAR_THREADS"); t && *t) options.sidecar.threads = std::atoi(t);
  return options;
}

std::string folder_of(const std::string& spec, const std::string& prefix) {
  const std::string dir = spec.substr(prefix.size());
  if (dir.empty()) throw std::invalid_argument("--semantics " + spec + ": no folder after '" + prefix + "'");
  return dir;
}

void require_labels(const std::string& spec, const ScanInfo& scan, const ScanNetLabelMap* label_map) {
  if (!scan.has_labels) {
    throw ScanError("--semantics " + spec + " needs the scan's 2D label images (label-filt), and this " + scan.layout +
                    " has none");
  }
  if (!label_map) {
    throw ScanError("--semantics " + spec + " needs the scan's label map (" + std::string(kScanNetLabelMapName) +
                    ") to turn label ids into classes; none was found beside the scan");
  }
}

}  // namespace

std::unique_ptr<Segmenter> make_segmenter(const std::string& spec, const ScanInfo& scan, const ClassSet& classes,
                                          const ScanNetLabelMap* label_map) {
  if (starts_with(spec, "npy:")) return std::make_unique<NpySegmenter>(folder_of(spec, "npy:"), classes, false);
  if (starts_with(spec, "npy-logits:")) {
    return std::make_unique<NpySegmenter>(folder_of(spec, "npy-logits:"), classes, true);
  }
  if (starts_with(spec, "png:")) {
    return std::make_unique<LabelPngSegmenter>(folder_of(spec, "png:"), classes, PixelBudget::for_annotations(scan));
  }
  if (starts_with(spec, "onnx:")) {
    return std::make_unique<OnnxSegmenter>(folder_of(spec, "onnx:"), classes, onnx_segmenter_options_from_env());
  }
  if (spec == "labels") {
    require_labels(spec, scan, label_map);
    return std::make_unique<GroundTruthSegmenter>(*label_map, classes);
  }
  for (const std::string name : {"simulated", "simulated-independent"}) {
    if (spec != name && !starts_with(spec, name + ":")) continue;
    uint64_t seed = 1;
    std::filesystem::path confusion_file;
    if (spec != name) {
      // SEED, then everything after the next ':' is the file (paths may hold ':').
      const std::string rest = spec.substr(name.size() + 1);
      const size_t colon = rest.find(':');
      const std::string seed_text = rest.substr(0, colon);
      const auto [end, ec] = std::from_chars(seed_text.data(), seed_text.data() + seed_text.size(), seed);
      if (seed_text.empty() || ec != std::errc() || end != seed_text.data() + seed_text.size()) {
        throw std::invalid_argument("--semantics " + spec + ": the seed '" + seed_text + "' is not a non-negative integer (" +
                                    name + "[:SEED[:CONFUSION_FILE]])");
      }
      if (colon != std::string::npos) {
        confusion_file = rest.substr(colon + 1);
        if (confusion_file.empty()) throw std::invalid_argument("--semantics " + spec + ": no confusion file after the seed");
      }
    }
    require_labels(name, scan, label_map);
    if (name == "simulated") {
      SimulatedNetworkOptions options;
      options.seed = seed;
      options.confusion_file = confusion_file;
      return std::make_unique<SimulatedNetworkSegmenter>(*label_map, classes, options);
    }
    SimulatedSegmenterOptions options;
    options.seed = seed;
    options.confusion_file = confusion_file;
    return std::make_unique<SimulatedSegmenter>(*label_map, classes, options);
  }
  throw std::invalid_argument("--semantics: unknown source '" + spec + "'; expected " + kSemanticsSpecHelp);
}

std::optional<ScanNetLabelMap> find_scannet_label_map(const fs::path& scan_path) {
  std::error_code ec;
  const fs::path dir = fs::is_directory(scan_path, ec) ? scan_path : fs::absolute(scan_path, ec).parent_path();
  // The ground truth's own search (the folder, its parent, its grandparent);
  // the scene name only matters to the other files.
  const fs::path found = find_scannet_ground_truth(dir, dir.filename().string()).label_map;
  if (found.empty()) return std::nullopt;
  return read_scannet_label_map(found);
}

}  // namespace semfuse::host
