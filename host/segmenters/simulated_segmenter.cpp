#include "host/segmenters/simulated_segmenter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "host/scan/pixel_budget.h"
#include "host/segmenters/annotations_at_depth.h"
#include "host/segmenters/ground_truth_segmenter.h"
#include "host/segmenters/noise_fields.h"
#include "host/segmenters/simulated_soft_output.h"

namespace semfuse::host {

namespace {

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("simulated segmenter: " + what);
}

double lerp(double a, double b, double t) { return a + (b - a) * t; }

// Salts that keep the independent draws of one frame apart.
enum Salt : uint64_t {
  kObjectPhase = 1, kObjectRight, kObjectMistake, kObjectCoverage, kObjectWhole,
  kCoverageField, kBleedOn, kErrorField, kErrorOn, kErrorClass, kPeakJitter,
  kBlobCount, kBlob,
};

// What an object is taken for in the frames of one hold window.
struct Verdict {
  int16_t predicted;
  double coverage;  // share of the object's coarse cells relabelled (0: none)
};

}  // namespace

SimulatedSegmenter::SimulatedSegmenter(const ScanNetLabelMap& map, const ClassSet& classes,
                                       SimulatedSegmenterOptions options)
    : options_(std::move(options)),
      classes_(static_cast<uint32_t>(classes.size())),
      table_(LabelClassTable::from_scannet_ids(map, classes)),
      confusion_(options_.confusion_file.empty() ? ConfusionMatrix::built_in(classes)
                                                 : ConfusionMatrix::from_file(options_.confusion_file, classes)),
      score_(classes) {
  for (size_t k = 0; k < classes_; ++k) {
    for (size_t c = 0; c < classes_; ++c) mistake_rows_.push_back(static_cast<float>(confusion_.mistake_probability(k, c)));
  }
  const SimulatedSegmenterOptions& o = options_;
  check(o.object_error_scale >= 0, "object_error_scale must not be negative");
  check(o.object_hold_frames >= 1, "object_hold_frames must be at least 1");
  check(o.bleed_pixels >= 0 && o.bleed_pixels <= 64, "bleed_pixels must be in [0, 64]");
  check(o.bleed_share >= 0 && o.bleed_share <= 1, "bleed_share must be in [0, 1]");
  check(o.edge_step > 0, "edge_step must be positive");
  check(o.cell_pixels >= 1, "cell_pixels must be at least 1");
  for (double e : {o.near_error, o.mid_error, o.far_error}) check(e >= 0 && e <= 1, "error rates must be in [0, 1]");
  check(0 <= o.near_full && o.near_full < o.near_depth && o.near_depth <= o.far_depth && o.far_depth < o.far_full,
        "depths must satisfy 0 <= near_full < near_depth <= far_depth < far_full");
  check(o.blobs_per_frame >= 0 && o.blobs_per_frame <= 100, "blobs_per_frame must be in [0, 100]");
  check(o.blob_radius >= 0 && o.blob_radius <= 1, "blob_radius must be in [0, 1]");
  check(o.peak_min > 0.5 && o.peak_min <= o.peak_max && o.peak_max <= 1, "peaks must satisfy 0.5 < peak_min <= peak_max <= 1");
}

std::string SimulatedSegmenter::describe() const {
  std::ostringstream s;
  s << "simulated-independent (seed " << options_.seed << ", "
    << (options_.confusion_file.empty() ? std::string("built-in confusions") : options_.confusion_file.string()) << ")";
  return s.str();
}

double SimulatedSegmenter::error_rate(double z) const {
  const SimulatedSegmenterOptions& o = options_;
  if (!(z > 0)) return o.mid_error;
  if (z <= o.near_full) return o.near_error;
  if (z < o.near_depth) return lerp(o.near_error, o.mid_error, (z - o.near_full) / (o.near_depth - o.near_full));
  if (z <= o.far_depth) return o.mid_error;
  if (z < o.far_full) return lerp(o.mid_error, o.far_error, (z - o.far_depth) / (o.far_full - o.far_depth));
  return o.far_error;
}

uint64_t SimulatedSegmenter::output_pixels(const ScanInfo& scan) const {
  return annotation_pixels_at_depth(scan);
}

ClassConfidences SimulatedSegmenter::segment(const Frame& frame, size_t) {
  if (frame.labels.empty()) return ClassConfidences{0, 0, classes_, {}};
  const SimulatedSegmenterOptions& o = options_;
  const AnnotationsAtDepth at(frame);
  const uint32_t width = at.width(), height = at.height();
  const size_t n = static_cast<size_t>(width) * height;
  const std::vector<int16_t> truth = table_.classes_of(at.labels(), label_image_name(frame));
  const std::span<const uint16_t> instances = at.instances();
  const double scale = width / 640.0;
  const uint64_t frame_key = hash_words({o.seed, frame.index});
  const CellField cells(hash_words({frame_key, kErrorField}), width, height, o.cell_pixels * scale);

  // Depth at the label pixels, in metres (0: none): the label image and
  // the depth image share the field of view (see confidences_at_depth).
  std::vector<float> depth(n, 0.0f);
  if (!frame.depth.empty() && frame.width > 0 && frame.height > 0) {
    const std::vector<uint32_t> cols = nearest_samples(width, frame.width);
    const std::vector<uint32_t> rows = nearest_samples(height, frame.height);
    for (uint32_t v = 0; v < height; ++v) {
      for (uint32_t u = 0; u < width; ++u) {
        depth[static_cast<size_t>(v) * width + u] =
            frame.depth[static_cast<size_t>(rows[v]) * frame.width + cols[u]] * frame.depth_unit;
      }
    }
  }

  std::vector<int16_t> predicted = truth;

  // 1. Object confusions. A verdict is drawn per object and hold window;
  // each object's windows start at its own phase so verdicts do not all
  // change on the same frame.
  {
    const bool have_instances = instances.size() == n;
    const auto decide = [&](uint64_t object, int16_t t) {
      const double phase = hash_uniform({o.seed, object, kObjectPhase}) * o.object_hold_frames;
      const uint64_t window = static_cast<uint64_t>(std::floor((frame.index + phase) / o.object_hold_frames));
      const double accuracy = std::clamp(1.0 - o.object_error_scale * (1.0 - confusion_.probability(t, t)), 0.0, 1.0);
      Verdict verdict{t, 0.0};
      if (hash_uniform({o.seed, object, window, kObjectRight}) >= accuracy) {
        verdict.predicted =
            static_cast<int16_t>(confusion_.draw_mistake(t, hash_uniform({o.seed, object, window, kObjectMistake})));
        // Half the time the whole object, else a part of it.
        verdict.coverage = hash_uniform({o.seed, object, window, kObjectWhole}) < 0.5
                               ? 1.0
                               : 0.3 + 0.7 * hash_uniform({o.seed, object, window, kObjectCoverage});
      }
      return verdict;
    };
    const CellField coverage_cells(hash_words({frame_key, kCoverageField}), width, height, 3 * o.cell_pixels * scale);
    const std::vector<double> coverage_value = coverage_cells.values(0);
    std::unordered_map<uint64_t, Verdict> verdicts;
    uint64_t last_object = ~uint64_t{0};
    const Verdict* verdict = nullptr;
    double offset = 0;
    for (size_t p = 0; p < n; ++p) {
      const int16_t t = truth[p];
      if (t < 0) continue;
      const uint64_t object = have_instances ? (static_cast<uint64_t>(instances[p]) << 16) | static_cast<uint64_t>(t)
                                             : (uint64_t{1} << 40) | static_cast<uint64_t>(t);
      // Runs of one object along a row are the rule: look up only on change.
      if (object != last_object) {
        last_object = object;
        auto it = verdicts.find(object);
        if (it == verdicts.end()) it = verdicts.emplace(object, decide(object, t)).first;
        verdict = &it->second;
        // Each object sees the coarse cells' numbers shifted by its own
        // offset, so objects are not all cut along the same cells.
        offset = hash_uniform({frame_key, object, kCoverageField});
      }
      if (verdict->coverage > 0) {
        double u = coverage_value[coverage_cells.cell_of(p)] + offset;
        if (u >= 1) u -= 1;
        if (u < verdict->coverage) predicted[p] = verdict->predicted;
      }
    }
  }

  // 2. Bleeding: the nearest labelled surface within `radius` pixels (a
  // separable minimum filter carrying its label); where it is a depth step
  // nearer than this pixel, its label spills over.
  const int radius = o.bleed_pixels > 0 ? std::max(1, static_cast<int>(std::lround(o.bleed_pixels * scale))) : 0;
  if (radius > 0) {
    constexpr float kFar = std::numeric_limits<float>::infinity();
    std::vector<float> row_min(n, kFar), near_depth(n, kFar);
    std::vector<int16_t> row_label(n, -1), near_label(n, -1);
    for (uint32_t v = 0; v < height; ++v) {
      for (uint32_t u = 0; u < width; ++u) {
        const size_t p = static_cast<size_t>(v) * width + u;
        const uint32_t lo = u >= static_cast<uint32_t>(radius) ? u - radius : 0;
        const uint32_t hi = std::min(width - 1, u + radius);
        for (uint32_t x = lo; x <= hi; ++x) {
          const size_t q = static_cast<size_t>(v) * width + x;
          if (predicted[q] >= 0 && depth[q] > 0 && depth[q] < row_min[p]) {
            row_min[p] = depth[q];
            row_label[p] = predicted[q];
          }
        }
      }
    }
    for (uint32_t v = 0; v < height; ++v) {
      const uint32_t lo = v >= static_cast<uint32_t>(radius) ? v - radius : 0;
      const uint32_t hi = std::min(height - 1, v + radius);
      for (uint32_t u = 0; u < width; ++u) {
        const size_t p = static_cast<size_t>(v) * width + u;
        for (uint32_t y = lo; y <= hi; ++y) {
          const size_t q = static_cast<size_t>(y) * width + u;
          if (row_min[q] < near_depth[p]) {
            near_depth[p] = row_min[q];
            near_label[p] = row_label[q];
          }
        }
      }
    }
    const std::vector<double> bleed_value = cells.values(kBleedOn);
    for (size_t p = 0; p < n; ++p) {
      if (truth[p] < 0 || near_label[p] < 0) continue;
      const float z = depth[p] > 0 ? depth[p] : kFar;  // a hole lies behind whatever is next to it
      if (near_depth[p] < z - (o.edge_step + 0.05 * near_depth[p]) && bleed_value[cells.cell_of(p)] < o.bleed_share) {
        predicted[p] = near_label[p];
      }
    }
  }

  // 3. Depth-dependent errors, a cell at a time: a pixel is wrong where its
  // cell's number falls below the error rate at its depth, so within a cell
  // the nearer or farther part goes first.
  const std::vector<double> error_value = cells.values(kErrorOn), error_class = cells.values(kErrorClass);
  for (size_t p = 0; p < n; ++p) {
    if (truth[p] < 0) continue;
    const uint32_t c = cells.cell_of(p);
    if (error_value[c] < error_rate(depth[p])) {
      predicted[p] = static_cast<int16_t>(confusion_.draw_mistake(truth[p], error_class[c]));
    }
  }

  // 4. Blobs: a Poisson number of lobed ellipses, each relabelled as one,
  // either over everything it covers or only over the class at its centre.
  {
    const double limit = std::exp(-o.blobs_per_frame);
    int blobs = 0;
    for (double product = hash_uniform({frame_key, kBlobCount, 0}); product > limit && blobs < 1000;) {
      ++blobs;
      product *= hash_uniform({frame_key, kBlobCount, static_cast<uint64_t>(blobs)});
    }
    for (int b = 0; b < blobs; ++b) {
      auto draw = [&](uint64_t k) { return hash_uniform({frame_key, kBlob, static_cast<uint64_t>(b), k}); };
      const double cu = draw(0) * width, cv = draw(1) * height;
      const double r = o.blob_radius * width * (0.5 + draw(2));
      const double aspect = 0.5 + 0.5 * draw(3), angle = draw(4) * std::numbers::pi;
      const double wobble = 0.25 * draw(5), phase = draw(6) * 2 * std::numbers::pi;
      const int lobes = 2 + static_cast<int>(draw(7) * 3);
      const size_t centre = static_cast<size_t>(std::min<double>(cv, height - 1)) * width +
                            static_cast<size_t>(std::min<double>(cu, width - 1));
      const int16_t centre_class = truth[centre];
      const bool same_class_only = centre_class >= 0 && draw(8) < 0.5;
      const int16_t target =
          centre_class >= 0 && draw(9) < 0.7
              ? static_cast<int16_t>(confusion_.draw_mistake(centre_class, draw(10)))
              : static_cast<int16_t>(std::min<double>(draw(10) * classes_, classes_ - 1));
      const double reach = r * (1 + wobble);
      const int v0 = std::max(0, static_cast<int>(cv - reach)), v1 = std::min<int>(height - 1, static_cast<int>(cv + reach));
      const int u0 = std::max(0, static_cast<int>(cu - reach)), u1 = std::min<int>(width - 1, static_cast<int>(cu + reach));
      const double ca = std::cos(angle), sa = std::sin(angle);
      for (int v = v0; v <= v1; ++v) {
        for (int u = u0; u <= u1; ++u) {
          const size_t p = static_cast<size_t>(v) * width + u;
          if (truth[p] < 0 || (same_class_only && truth[p] != centre_class)) continue;
          const double dx = u + 0.5 - cu, dy = v + 0.5 - cv;
          const double x = dx * ca + dy * sa, y = (-dx * sa + dy * ca) / aspect;
          if (std::hypot(x, y) < r * (1 + wobble * std::sin(lobes * std::atan2(y, x) + phase))) predicted[p] = target;
        }
      }
    }
  }

  // 5. Soft outputs (simulated_soft_output.h): the argmax is the prediction.
  ClassConfidences out = ClassConfidences::zeros(width, height, classes_);
  const uint32_t nc = classes_;
  const double worst = std::max(o.near_error, o.far_error);
  const std::vector<double> peak_jitter = cells.values(kPeakJitter);
  for (size_t p = 0; p < n; ++p) {
    const int16_t t = truth[p];
    if (t < 0) continue;
    const size_t k = static_cast<size_t>(predicted[p]);
    const double quality = worst > o.mid_error ? std::clamp(1.0 - (error_rate(depth[p]) - o.mid_error) / (worst - o.mid_error), 0.0, 1.0) : 1.0;
    add_soft_output(out.values.data() + p * nc, nc, static_cast<size_t>(t), k, quality, peak_jitter[cells.cell_of(p)],
                    {o.peak_min, o.peak_max}, &mistake_rows_[k * nc]);  // the row is 0 at k
  }

  // The argmax of every pixel is its prediction (see above).
  score_.add_labels(predicted, truth);
  return out;
}

}  // namespace semfuse::host
