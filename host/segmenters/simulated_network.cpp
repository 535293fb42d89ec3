#include "host/segmenters/simulated_network.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "host/segmenters/ground_truth_segmenter.h"
#include "host/segmenters/noise_fields.h"
#include "host/segmenters/simulated_soft_output.h"

namespace semfuse::host {

namespace {

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("simulated network: " + what);
}

double lerp(double a, double b, double t) { return a + (b - a) * t; }

// Salts that keep the independent draws apart.
enum Salt : uint64_t {
  kSystematic = 101, kSystematicClass, kAzimuthPhase, kElevationPhase, kDistancePhase, kViewRight, kViewClass,
  kPartial, kCoverage, kCoverageCell, kCellPhase, kCellError, kCellClass, kCellBleed, kPriority, kPeakJitter, kChunkPhase,
};

// rdfnet_lite's confusion on synth seed 201 (300 frames, 320x240), pixels
// with depth: per true nyu40 id, (predicted id, per mille) of every entry
// of at least 0.5%. semfuse-segmenter-score --confusion-out measures it.
struct ConfusionRow {
  uint16_t truth;
  std::vector<std::pair<uint16_t, int>> predicted;
};
const std::vector<ConfusionRow>& rdfnet_lite_rows() {
  static const std::vector<ConfusionRow> rows = {
      {1, {{1, 877}, {2, 11}, {3, 5}, {8, 15}, {9, 22}, {10, 11}, {12, 6}, {14, 24}, {16, 15}}},
      {2, {{2, 954}, {3, 9}, {4, 8}, {5, 13}}},
      {3, {{1, 5}, {2, 46}, {3, 835}, {6, 7}, {14, 104}}},
      {4, {{1, 29}, {2, 111}, {4, 819}, {12, 21}, {16, 12}}},
      {5, {{2, 153}, {5, 836}, {14, 6}}},
      {6, {{1, 20}, {2, 83}, {3, 6}, {6, 857}, {10, 29}}},
      {8, {{1, 5}, {2, 77}, {8, 918}}},
      {9, {{1, 54}, {8, 9}, {9, 874}, {16, 59}}},
      {10, {{1, 7}, {2, 32}, {8, 61}, {10, 892}, {16, 9}}},
      {11, {{1, 660}, {8, 340}}},
      {12, {{1, 6}, {12, 986}}},
      {14, {{1, 6}, {2, 34}, {3, 780}, {5, 37}, {6, 10}, {14, 133}}},
      {16, {{1, 12}, {2, 23}, {8, 7}, {9, 15}, {10, 96}, {16, 838}}},
      {24, {{1, 492}, {4, 20}, {24, 335}, {28, 116}, {36, 32}}},
      {28, {{1, 537}, {12, 7}, {24, 8}, {28, 416}, {36, 30}}},
      {33, {{1, 280}, {2, 51}, {12, 271}, {14, 15}, {24, 5}, {34, 76}, {36, 301}}},
      {34, {{1, 232}, {2, 59}, {12, 114}, {14, 164}, {24, 17}, {34, 351}, {36, 57}}},
      {36, {{1, 128}, {2, 13}, {12, 124}, {24, 51}, {28, 91}, {36, 591}}},
      {39, {{1, 62}, {2, 58}, {3, 101}, {5, 22}, {8, 10}, {10, 201}, {14, 542}}},
  };
  return rows;
}

// A bin of a value that each key places at its own offset, so that the
// verdicts of different objects do not all change at the same edge.
int64_t offset_bin(double value, double width, double phase) {
  return static_cast<int64_t>(std::floor(value / width + phase));
}

// For every pixel, the labelled pixel of least `key` within `radius`
// pixels (a square window, as a separable minimum filter), with its label.
// Pixels whose label is negative take no part.
void window_minimum(const std::vector<float>& key, const std::vector<int16_t>& label, uint32_t width,
                    uint32_t height, int radius, std::vector<float>& min_key, std::vector<int16_t>& min_label) {
  constexpr float kNone = std::numeric_limits<float>::infinity();
  const size_t n = static_cast<size_t>(width) * height;
  std::vector<float> row_key(n, kNone);
  std::vector<int16_t> row_label(n, -1);
  for (uint32_t v = 0; v < height; ++v) {
    for (uint32_t u = 0; u < width; ++u) {
      const size_t p = static_cast<size_t>(v) * width + u;
      const uint32_t lo = u >= static_cast<uint32_t>(radius) ? u - radius : 0;
      const uint32_t hi = std::min(width - 1, u + radius);
      for (uint32_t x = lo; x <= hi; ++x) {
        const size_t q = static_cast<size_t>(v) * width + x;
        if (label[q] >= 0 && key[q] < row_key[p]) {
          row_key[p] = key[q];
          row_label[p] = label[q];
        }
      }
    }
  }
  min_key.assign(n, kNone);
  min_label.assign(n, -1);
  for (uint32_t v = 0; v < height; ++v) {
    const uint32_t lo = v >= static_cast<uint32_t>(radius) ? v - radius : 0;
    const uint32_t hi = std::min(height - 1, v + radius);
    for (uint32_t u = 0; u < width; ++u) {
      const size_t p = static_cast<size_t>(v) * width + u;
      for (uint32_t y = lo; y <= hi; ++y) {
        const size_t q = static_cast<size_t>(y) * width + u;
        if (row_key[q] < min_key[p]) {
          min_key[p] = row_key[q];
          min_label[p] = row_label[q];
        }
      }
    }
  }
}

// The viewing bin of something at `where` seen from a camera at `eye`:
// azimuth, elevation and distance, each binned at the key's own offsets.
uint64_t viewing_bin(const Eigen::Vector3d& eye, const Eigen::Vector3d& where, uint64_t key,
                     const SimulatedNetworkOptions& o) {
  const Eigen::Vector3d v = eye - where;  // towards the camera
  const double distance = std::max(v.norm(), 1e-3);
  const double azimuth = std::atan2(v.y(), v.x()) * 180.0 / std::numbers::pi;
  const double elevation = std::atan2(v.z(), std::hypot(v.x(), v.y())) * 180.0 / std::numbers::pi;
  const int64_t a = offset_bin(azimuth + 180.0, o.direction_bin_degrees, hash_uniform({key, kAzimuthPhase}));
  const int64_t a_wrapped = a % std::max<int64_t>(1, static_cast<int64_t>(std::ceil(360.0 / o.direction_bin_degrees)));
  const int64_t e = offset_bin(elevation + 90.0, o.direction_bin_degrees, hash_uniform({key, kElevationPhase}));
  const int64_t d = offset_bin(std::log(distance), std::log(o.distance_bin_ratio), hash_uniform({key, kDistancePhase}));
  return hash_words({static_cast<uint64_t>(a_wrapped), static_cast<uint64_t>(e), static_cast<uint64_t>(d + 1000)});
}

struct ObjectView {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  uint64_t points = 0;
  int16_t truth = -1;
  int16_t predicted = -1;
  double coverage = 0;  // share of the object's 3D cells relabelled (0: none)
  bool systematic = false;
  uint64_t view = 0;
};

// What a 3D cell does from one viewing bin.
struct CellDraws {
  double error, error_class, bleed;
  double jitter;  // of the confidence peak, the same from every view
};

}  // namespace

ConfusionMatrix SimulatedNetworkSegmenter::built_in_confusion(const ClassSet& classes) {
  const ConfusionMatrix fallback = ConfusionMatrix::built_in(classes);
  const size_t n = classes.size();
  std::vector<double> weights(n * n);
  for (size_t t = 0; t < n; ++t) {
    for (size_t c = 0; c < n; ++c) weights[t * n + c] = fallback.probability(t, c);
  }
  for (const ConfusionRow& row : rdfnet_lite_rows()) {
    const std::optional<size_t> t = classes.index_of(row.truth);
    if (!t) continue;
    std::vector<double> mine(n, 0.0);
    double total = 0;
    for (const auto& [id, per_mille] : row.predicted) {
      if (const std::optional<size_t> c = classes.index_of(id)) {
        mine[*c] += per_mille;
        total += per_mille;
      }
    }
    if (total > 0) std::copy(mine.begin(), mine.end(), weights.begin() + static_cast<ptrdiff_t>(*t * n));
  }
  return ConfusionMatrix(n, std::move(weights));
}

SimulatedNetworkSegmenter::SimulatedNetworkSegmenter(const ScanNetLabelMap& map, const ClassSet& classes,
                                                     SimulatedNetworkOptions options)
    : options_(std::move(options)),
      classes_(static_cast<uint32_t>(classes.size())),
      table_(LabelClassTable::from_scannet_ids(map, classes)),
      confusion_(options_.confusion_file.empty() ? built_in_confusion(classes)
                                                 : ConfusionMatrix::from_file(options_.confusion_file, classes)),
      score_(classes) {
  for (size_t k = 0; k < classes_; ++k) {
    for (size_t c = 0; c < classes_; ++c) mistake_rows_.push_back(static_cast<float>(confusion_.mistake_probability(k, c)));
  }
  const SimulatedNetworkOptions& o = options_;
  check(o.object_error_scale >= 0, "object_error_scale must not be negative");
  check(o.systematic_share >= 0 && o.systematic_share <= 1, "systematic_share must be in [0, 1]");
  check(o.direction_bin_degrees >= 1 && o.direction_bin_degrees <= 360, "direction_bin_degrees must be in [1, 360]");
  check(o.distance_bin_ratio > 1, "distance_bin_ratio must be above 1");
  check(o.partial_share >= 0 && o.partial_share <= 1, "partial_share must be in [0, 1]");
  check(o.object_near_error >= 0 && o.object_near_error <= 1 && o.object_far_error >= 0 && o.object_far_error <= 1,
        "object near and far errors must be in [0, 1]");
  check(o.cell_size > 0 && o.chunk_size > 0, "cell_size and chunk_size must be positive");
  for (double e : {o.near_error, o.mid_error, o.far_error}) check(e >= 0 && e <= 1, "error rates must be in [0, 1]");
  check(0 <= o.near_full && o.near_full < o.near_depth && o.near_depth <= o.far_depth && o.far_depth < o.far_full,
        "depths must satisfy 0 <= near_full < near_depth <= far_depth < far_full");
  check(o.bleed_pixels >= 0 && o.bleed_pixels <= 64, "bleed_pixels must be in [0, 64]");
  check(o.bleed_share >= 0 && o.bleed_share <= 1, "bleed_share must be in [0, 1]");
  check(o.edge_step > 0, "edge_step must be positive");
  check(o.crease_degrees > 0 && o.crease_degrees < 180, "crease_degrees must be in (0, 180)");
  check(o.peak_min > 0.5 && o.peak_min <= o.peak_max && o.peak_max <= 1, "peaks must satisfy 0.5 < peak_min <= peak_max <= 1");
}

std::string SimulatedNetworkSegmenter::describe() const {
  std::ostringstream s;
  s << "simulated network (seed " << options_.seed << ", "
    << (options_.confusion_file.empty() ? std::string("rdfnet_lite's confusions") : options_.confusion_file.string())
    << ")";
  return s.str();
}

double SimulatedNetworkSegmenter::near_shape(double z) const {
  const SimulatedNetworkOptions& o = options_;
  if (!(z > 0) || z >= o.near_depth) return 0;
  if (z <= o.near_full) return 1;
  return (o.near_depth - z) / (o.near_depth - o.near_full);
}

double SimulatedNetworkSegmenter::far_shape(double z) const {
  const SimulatedNetworkOptions& o = options_;
  if (!(z > o.far_depth)) return 0;
  if (z >= o.far_full) return 1;
  return (z - o.far_depth) / (o.far_full - o.far_depth);
}

double SimulatedNetworkSegmenter::error_rate(double z) const {
  const SimulatedNetworkOptions& o = options_;
  return lerp(lerp(o.mid_error, o.near_error, near_shape(z)), o.far_error, far_shape(z));
}

uint64_t SimulatedNetworkSegmenter::output_pixels(const ScanInfo& scan) const {
  return static_cast<uint64_t>(scan.depth_width) * scan.depth_height;
}

ClassConfidences SimulatedNetworkSegmenter::segment(const Frame& frame, size_t) {
  if (frame.labels.empty() || frame.width == 0 || frame.height == 0) return ClassConfidences{0, 0, classes_, {}};
  const SimulatedNetworkOptions& o = options_;
  const uint32_t width = frame.width, height = frame.height;
  const size_t n = static_cast<size_t>(width) * height;

  // Truth and instances at the depth image's pixels.
  const std::vector<int16_t> label_truth = table_.classes_of(frame.labels, label_image_name(frame));
  const bool have_instances = frame.instances.size() == frame.labels.size();
  const std::vector<uint32_t> cols = nearest_samples(width, frame.label_width);
  const std::vector<uint32_t> rows = nearest_samples(height, frame.label_height);
  std::vector<int16_t> truth(n);
  std::vector<uint64_t> object(n, 0);
  for (uint32_t v = 0; v < height; ++v) {
    for (uint32_t u = 0; u < width; ++u) {
      const size_t p = static_cast<size_t>(v) * width + u;
      const size_t q = static_cast<size_t>(rows[v]) * frame.label_width + cols[u];
      truth[p] = label_truth[q];
      if (truth[p] < 0) continue;
      object[p] = have_instances && frame.instances[q] != 0
                      ? (static_cast<uint64_t>(frame.instances[q]) << 16) | static_cast<uint64_t>(truth[p])
                      : (uint64_t{1} << 40) | static_cast<uint64_t>(truth[p]);
    }
  }

  // Points in camera and world space (z = 0: no depth).
  const Eigen::Matrix4d pose = frame.pose_valid ? frame.camera_to_world : Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d rotation = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3d eye = pose.topRightCorner<3, 1>();
  const auto& k = frame.intrinsics;
  std::vector<Eigen::Vector3f> camera(n, Eigen::Vector3f::Zero());
  std::vector<float> depth(n, 0.0f);
  for (uint32_t v = 0; v < height; ++v) {
    for (uint32_t u = 0; u < width; ++u) {
      const size_t p = static_cast<size_t>(v) * width + u;
      const float z = frame.depth.size() == n ? frame.depth[p] * frame.depth_unit : 0.0f;
      if (!(z > 0) || !(k.fx > 0) || !(k.fy > 0)) continue;
      depth[p] = z;
      camera[p] = Eigen::Vector3f((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
    }
  }
  const auto world = [&](size_t p) -> Eigen::Vector3d { return rotation * camera[p].cast<double>() + eye; };

  // 1. Object verdicts, from each object's viewing bin. The verdict's unit
  // is the part of an object within one chunk of space (chunk_size
  // across, a grid each object places at its own offset): the whole of
  // most furniture, a stretch of a wall or floor, as a network errs on a
  // patch of a wall rather than on all of it.
  std::vector<uint64_t> part(n, 0);
  std::unordered_map<uint64_t, ObjectView> objects;
  {
    uint64_t last_object = ~uint64_t{0}, last_part = 0;
    ObjectView* view_of_part = nullptr;  // unordered_map keeps it valid
    double phase = 0;
    for (size_t p = 0; p < n; ++p) {
      if (truth[p] < 0) continue;
      if (object[p] != last_object) {
        last_object = object[p];
        phase = hash_uniform({o.seed, object[p], kChunkPhase});
      }
      uint64_t chunk = 0;  // pixels without depth: the part of no chunk
      if (depth[p] > 0) {
        const Eigen::Vector3d x = world(p) / o.chunk_size;
        chunk = hash_words({static_cast<uint64_t>(std::floor(x.x() + phase)), static_cast<uint64_t>(std::floor(x.y() + phase)),
                            static_cast<uint64_t>(std::floor(x.z() + phase)), 1});
      }
      part[p] = hash_words({o.seed, object[p], chunk});
      if (part[p] != last_part) {
        last_part = part[p];
        view_of_part = &objects[part[p]];
      }
      ObjectView& view = *view_of_part;
      view.truth = truth[p];
      if (depth[p] > 0) {
        view.sum += world(p);
        ++view.points;
      }
    }
  }
  for (auto& [key, view] : objects) {
    // Without depth, the part is taken to lie 2 m ahead.
    const Eigen::Vector3d centre =
        view.points ? Eigen::Vector3d(view.sum / static_cast<double>(view.points)) : Eigen::Vector3d(eye + rotation.col(2) * 2.0);
    const double distance = (centre - eye).norm();
    view.view = viewing_bin(eye, centre, key, o);
    const int16_t t = view.truth;
    const double base = std::clamp(o.object_error_scale * (1.0 - confusion_.probability(t, t)), 0.0, 1.0);
    const double systematic = base * o.systematic_share;
    // Near and far views add their own error on top of the rest.
    const double by_distance = lerp(lerp(0.0, o.object_near_error, near_shape(distance)), o.object_far_error, far_shape(distance));
    const double rest = 1.0 - (1.0 - base * (1.0 - o.systematic_share) / std::max(1e-9, 1.0 - systematic)) * (1.0 - by_distance);
    uint64_t verdict_key = 0;
    if (hash_uniform({key, kSystematic}) < systematic) {
      view.systematic = true;
      verdict_key = hash_words({key, kSystematic});
    } else if (hash_uniform({key, view.view, kViewRight}) < rest) {
      verdict_key = hash_words({key, view.view, kViewRight});
    }
    view.predicted = t;
    if (verdict_key != 0) {
      view.predicted = static_cast<int16_t>(confusion_.draw_mistake(t, hash_uniform({verdict_key, kViewClass})));
      view.coverage = hash_uniform({verdict_key, kPartial}) < o.partial_share
                          ? 0.3 + 0.7 * hash_uniform({verdict_key, kCoverage})
                          : 1.0;
    }
  }

  // 3D cells: each pixel's cell, and what the cell does from the frame.
  std::unordered_map<uint64_t, CellDraws> cells;
  std::vector<uint64_t> cell_of(n, 0);
  std::vector<const CellDraws*> draws_of(n, nullptr);
  {
    const double phase = hash_uniform({o.seed, kCellPhase});
    uint64_t last = 0;
    const CellDraws* last_draws = nullptr;
    for (size_t p = 0; p < n; ++p) {
      if (truth[p] < 0 || !(depth[p] > 0)) continue;
      const Eigen::Vector3d x = world(p) / o.cell_size;
      const int64_t cx = static_cast<int64_t>(std::floor(x.x() + phase));
      const int64_t cy = static_cast<int64_t>(std::floor(x.y() + phase));
      const int64_t cz = static_cast<int64_t>(std::floor(x.z() + phase));
      const uint64_t cell = hash_words({o.seed, static_cast<uint64_t>(cx), static_cast<uint64_t>(cy), static_cast<uint64_t>(cz)});
      cell_of[p] = cell;
      if (cell != last || !last_draws) {
        auto it = cells.find(cell);
        if (it == cells.end()) {
          const Eigen::Vector3d centre = (Eigen::Vector3d(cx, cy, cz).array() + 0.5 - phase).matrix() * o.cell_size;
          const uint64_t view = viewing_bin(eye, centre, cell, o);
          it = cells.emplace(cell, CellDraws{hash_uniform({cell, view, kCellError}), hash_uniform({cell, view, kCellClass}),
                                             hash_uniform({cell, view, kCellBleed}), hash_uniform({cell, kPeakJitter})})
                   .first;
        }
        last = cell;
        last_draws = &it->second;
      }
      draws_of[p] = last_draws;
    }
  }

  std::vector<int16_t> predicted = truth;
  uint64_t last_part = 0;
  const ObjectView* view_of_part = nullptr;
  for (size_t p = 0; p < n; ++p) {
    if (truth[p] < 0) continue;
    if (part[p] != last_part || !view_of_part) {
      last_part = part[p];
      view_of_part = &objects.at(part[p]);
    }
    const ObjectView& view = *view_of_part;
    if (view.coverage <= 0) continue;
    // Partial verdicts cover the object's 3D cells below its coverage, the
    // same cells from every view; pixels without depth go with the whole.
    const bool covered = view.coverage >= 1.0 || cell_of[p] == 0 ||
                         hash_uniform({cell_of[p], object[p], kCoverageCell}) < view.coverage;
    if (covered) predicted[p] = view.predicted;
  }

  // 2. Bleeding at depth steps and creases.
  const double scale = width / 640.0;
  const int radius = o.bleed_pixels > 0 ? std::max(1, static_cast<int>(std::lround(o.bleed_pixels * scale))) : 0;
  if (radius > 0) {
    const auto bleeds_here = [&](size_t p) { return !draws_of[p] || draws_of[p]->bleed < o.bleed_share; };
    constexpr float kFar = std::numeric_limits<float>::infinity();
    // Depth steps: the nearest surface within the radius, where it is a
    // step nearer than this pixel, spills its label over.
    std::vector<float> near_depth;
    std::vector<int16_t> near_label;
    std::vector<float> key(n);
    for (size_t p = 0; p < n; ++p) key[p] = depth[p] > 0 ? depth[p] : kFar;
    window_minimum(key, predicted, width, height, radius, near_depth, near_label);
    // Creases: the normals `radius` pixels either side differ by more than
    // crease_degrees; there the object of least priority (a hash of the
    // object, so the same side wins from every view) spills over.
    std::vector<Eigen::Vector3f> normal(n, Eigen::Vector3f::Zero());
    for (uint32_t v = static_cast<uint32_t>(radius); v + radius < height; ++v) {
      for (uint32_t u = static_cast<uint32_t>(radius); u + radius < width; ++u) {
        const size_t p = static_cast<size_t>(v) * width + u;
        const size_t l = p - radius, r = p + radius, t = p - static_cast<size_t>(radius) * width,
                     b = p + static_cast<size_t>(radius) * width;
        // No normal across a depth step: that edge is the step's to bleed.
        const float step = static_cast<float>(o.edge_step + 0.05 * depth[p]);
        const auto near = [&](size_t q) { return depth[q] > 0 && std::abs(depth[q] - depth[p]) < step; };
        if (!(depth[p] > 0 && near(l) && near(r) && near(t) && near(b))) continue;
        const Eigen::Vector3f n3 = (camera[r] - camera[l]).cross(camera[b] - camera[t]);
        if (n3.norm() > 0) normal[p] = n3.normalized();
      }
    }
    const float crease_cos = static_cast<float>(std::cos(o.crease_degrees * std::numbers::pi / 180.0));
    std::vector<float> priority(n, kFar);
    uint64_t last_object = ~uint64_t{0};
    float last_priority = 0;
    for (size_t p = 0; p < n; ++p) {
      if (truth[p] < 0) continue;
      if (object[p] != last_object) {
        last_object = object[p];
        last_priority = static_cast<float>(hash_uniform({o.seed, object[p], kPriority}));
      }
      priority[p] = last_priority;
    }
    std::vector<float> least_priority;
    std::vector<int16_t> least_label;
    window_minimum(priority, predicted, width, height, radius, least_priority, least_label);
    const std::vector<int16_t> before = predicted;
    for (uint32_t v = 0; v < height; ++v) {
      for (uint32_t u = 0; u < width; ++u) {
        const size_t p = static_cast<size_t>(v) * width + u;
        if (truth[p] < 0 || !bleeds_here(p)) continue;
        const float z = depth[p] > 0 ? depth[p] : kFar;  // a hole lies behind whatever is next to it
        if (near_label[p] >= 0 && near_depth[p] < z - (o.edge_step + 0.05 * near_depth[p])) {
          predicted[p] = near_label[p];
          continue;
        }
        if (least_label[p] < 0 || least_label[p] == before[p] || !(least_priority[p] < priority[p])) continue;
        bool crease = false;
        const auto differ = [&](size_t a, size_t b) {
          return normal[a].squaredNorm() > 0 && normal[b].squaredNorm() > 0 && normal[a].dot(normal[b]) < crease_cos;
        };
        if (u >= static_cast<uint32_t>(radius) && u + radius < width) crease = differ(p - radius, p + radius);
        if (!crease && v >= static_cast<uint32_t>(radius) && v + radius < height) {
          crease = differ(p - static_cast<size_t>(radius) * width, p + static_cast<size_t>(radius) * width);
        }
        if (crease) predicted[p] = least_label[p];
      }
    }
  }

  // 3. Regional errors by depth: a cell is wrong from this viewing bin
  // where its number falls below the error rate at the pixel's depth.
  for (size_t p = 0; p < n; ++p) {
    if (truth[p] < 0 || !draws_of[p]) continue;
    if (draws_of[p]->error < error_rate(depth[p])) {
      predicted[p] = static_cast<int16_t>(confusion_.draw_mistake(truth[p], draws_of[p]->error_class));
    }
  }

  // 4. Soft outputs, as simulated-independent's (simulated_soft_output.h):
  // the argmax is the prediction.
  ClassConfidences out = ClassConfidences::zeros(width, height, classes_);
  const uint32_t nc = classes_;
  const double worst = std::max(o.near_error, o.far_error);
  for (size_t p = 0; p < n; ++p) {
    const int16_t t = truth[p];
    if (t < 0) continue;
    const size_t kp = static_cast<size_t>(predicted[p]);
    const double quality =
        worst > o.mid_error ? std::clamp(1.0 - (error_rate(depth[p]) - o.mid_error) / (worst - o.mid_error), 0.0, 1.0) : 1.0;
    const double jitter = draws_of[p] ? draws_of[p]->jitter : 0.5;
    add_soft_output(out.values.data() + p * nc, nc, static_cast<size_t>(t), kp, quality, jitter,
                    {o.peak_min, o.peak_max}, &mistake_rows_[kp * nc]);
  }

  score_.add_labels(predicted, truth);
  return out;
}

}  // namespace semfuse::host
