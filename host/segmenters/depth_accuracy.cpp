#include "host/segmenters/depth_accuracy.h"

#include <algorithm>
#include <stdexcept>

#include "host/segmenters/label_classes.h"

namespace semfuse::host {

std::vector<DepthAccuracy::Bin> DepthAccuracy::bins(double min_pixels) const {
  std::vector<Bin> out;
  for (size_t b = 0; b < total.size(); ++b) {
    if (total[b] < min_pixels) continue;
    out.push_back({(static_cast<double>(b) + 0.5) * bin_m, correct[b] / total[b], total[b]});
  }
  return out;
}

DepthAccuracyCurve DepthAccuracy::fit() const {
  std::vector<double> depths, accuracies, weights;
  for (const Bin& b : bins()) {
    depths.push_back(b.depth);
    accuracies.push_back(b.accuracy);
    weights.push_back(b.pixels);
  }
  return DepthAccuracyCurve::fit(depths, accuracies, weights);
}

std::optional<DepthAccuracy> measure_depth_accuracy(ScanSource& scan, const std::string& scan_name,
                                                    const ScanNetLabelMap& label_map, const ClassSet& classes,
                                                    Segmenter& segmenter, const std::vector<size_t>& positions,
                                                    const DepthAccuracyOptions& options) {
  if (options.every == 0 || !(options.bin_m > 0.0)) throw std::invalid_argument("depth accuracy: bad options");
  const LabelClassTable table = LabelClassTable::from_scannet_ids(label_map, classes);
  DepthAccuracy acc;
  acc.bin_m = options.bin_m;
  const size_t bins = static_cast<size_t>(8.0 / options.bin_m) + 1;
  acc.correct.assign(bins, 0.0);
  acc.total.assign(bins, 0.0);

  const size_t scored = (positions.size() + options.every - 1) / options.every;
  for (size_t i = 0; i < positions.size(); i += options.every) {
    if (options.stop && options.stop->load()) return std::nullopt;
    const size_t pos = positions[i];
    const Frame frame = scan.read_frame(pos);
    if (options.progress) options.progress(i / options.every + 1, scored);
    if (frame.labels.empty()) continue;
    const ClassConfidences conf = confidences_at_depth(segmenter.segment(frame, pos), frame.width, frame.height);
    const std::vector<int16_t> truth = table.classes_of(frame.labels, scan_name + " frame " + std::to_string(frame.index));
    const std::vector<uint32_t> lu = nearest_samples(frame.width, frame.label_width);
    const std::vector<uint32_t> lv = nearest_samples(frame.height, frame.label_height);
    for (uint32_t v = 0; v < frame.height; ++v) {
      for (uint32_t u = 0; u < frame.width; ++u) {
        const size_t p = static_cast<size_t>(v) * frame.width + u;
        const int16_t t = truth[static_cast<size_t>(lv[v]) * frame.label_width + lu[u]];
        if (t == LabelClassTable::kNoClass || frame.depth[p] == 0) continue;
        const double d = frame.depth[p] * frame.depth_unit;
        const size_t b = std::min(bins - 1, static_cast<size_t>(d / options.bin_m));
        const auto predicted = argmax_class(conf, p);
        acc.total[b] += 1.0;
        if (predicted && static_cast<int16_t>(*predicted) == t) acc.correct[b] += 1.0;
      }
    }
    ++acc.frames;
  }
  return acc;
}

nlohmann::json depth_weight_json(const DepthAccuracy& accuracy, const DepthAccuracyCurve& curve,
                                 const std::filesystem::path& scan, const std::string& semantics,
                                 const std::string& source) {
  nlohmann::json rows = nlohmann::json::array();
  for (const DepthAccuracy::Bin& b : accuracy.bins()) {
    rows.push_back({{"depth", b.depth}, {"accuracy", b.accuracy}, {"pixels", b.pixels}});
  }
  return {{"scan", std::filesystem::absolute(scan).string()},
          {"semantics", semantics},
          {"source", source},
          {"frames", accuracy.frames},
          {"bins", rows},
          {"coefficients", curve.coefficients},
          {"depth_range", {curve.depth_lo, curve.depth_hi}},
          {"depth_weight", curve.to_string()}};
}

}  // namespace semfuse::host
