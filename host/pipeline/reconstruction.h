#pragma once
// One scan's reconstruction: frames from a ScanSource, decoded ahead on
// worker threads, fused into a fresh sparse volume, meshed; with a CRF, the
// mesh refined once the volume is freed. All state lives in the object, so
// one process can reconstruct many scans in turn. The memory budget holds
// the frames in flight first (host/pipeline/frame_memory.h), the volume the
// rest, and the CRF after it (host/crf/crf_memory.h).

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/crf/dense_crf.h"
#include "engine/fusion/semantic_fusion.h"
#include "engine/fusion/tsdf_integrator.h"
#include "engine/mesh/triangle_mesh.h"
#include "engine/util/stopwatch.h"
#include "host/pipeline/timings.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/segmenter.h"
#include "host/semantics/class_set.h"
#include "host/semantics/reliability.h"

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host {

// Semantic fusion: where the per-frame class confidences come from and how
// they are weighted (seed 002, section 5.1).
struct SemanticOptions {
  ClassSet classes = ClassSet::scannet20();
  std::unique_ptr<Segmenter> segmenter;  // host/segmenters (make_segmenter)
  bool naive_weights = false;            // W_F = 1 (ablation)
  DepthAccuracyCurve depth_weight = DepthAccuracyCurve::paper_like();
  BoundaryWeightParams boundary;
  float band_voxels = 0.0f;              // engine::SemanticParams::band_voxels (0: the truncation band)
  size_t lookahead = 1;                  // frames segmented ahead of fusion
};

struct ReconstructOptions {
  engine::TsdfParams tsdf;
  std::shared_ptr<SemanticOptions> semantics;  // null: geometry only
  // With semantics: the CRF of seed 002 (eq. 5-11) on the mesh, after
  // meshing; the mesh's class confidences become its marginals.
  std::optional<engine::CrfParams> crf;
  // The run's memory budget, device and host together (host/runtime/
  // memory_budget.h); 0: the device's default.
  uint64_t max_memory_bytes = 0;
  FrameSelection frames;
  unsigned decode_threads = 2;
  size_t prefetch_depth = 4;
  // GPU time per stage on every fusion frame and for meshing; otherwise on
  // every 8th fusion frame and not for meshing (timestamps cost time).
  bool gpu_timings = false;
};

struct ReconstructResult {
  engine::TriangleMesh mesh;
  size_t frames_total = 0;       // frames selected
  size_t frames_integrated = 0;
  size_t frames_skipped = 0;     // invalid poses
  bool interrupted = false;
  uint32_t live_blocks = 0;
  uint64_t out_of_range_blocks = 0;  // blocks beyond the volume's coordinate range, left out
  // The fused frames' depth, looked at only as far as needed to say why a
  // mesh came out empty: frame after frame until a pixel lies within the
  // depth range.
  struct DepthSeen {
    bool any = false;                // some pixel holds depth
    bool in_range = false;           // some pixel lies within the depth range
    float min_m = 0.0f, max_m = 0.0f;  // of the pixels with depth looked at
    float depth_unit = 0.0f;         // metres per unit, of the last frame looked at
  };
  DepthSeen depth_seen;
  // What the run did that is surely not what was meant (an empty mesh from
  // a scan with frames, blocks left out of the volume), each one line
  // saying why it may be: for stderr and report.json.
  std::vector<std::string> warnings;
  uint64_t volume_bytes = 0;
  uint64_t memory_budget_bytes = 0;     // the budget that applied
  uint64_t frames_in_flight_bytes = 0;  // its part held for the frames in flight (the volume had the rest)
  double semantic_bytes_per_voxel = 0.0;  // with semantics
  std::optional<SegmentationStats> segmenter_stats;  // the 2D source's own scores, where it keeps them
  std::optional<engine::CrfStats> crf_stats;         // with options.crf
  Timings timings;               // per-frame series and one-off stages
  // Started when the first frame's decoding began: end-to-end times start
  // here, after the volume and the pipelines are set up.
  engine::Stopwatch since_first_frame;
};

// The engine's views of a decoded frame and of the semantic options (the
// frame's buffers are borrowed, not copied).
engine::FusionFrame fusion_frame_of(const Frame& frame);
// Class count, layout classes (wall and floor, NYU40 ids 1 and 2, take the
// boundary weight W^B) and band of `semantics`.
engine::SemanticParams semantic_params_for(const SemanticOptions& semantics);

// Called after each frame with (frames done, frames total).
using ProgressCallback = std::function<void(size_t, size_t)>;

class Reconstruction {
 public:
  Reconstruction(engine::vk::Context& context, ReconstructOptions options);

  // Stops early (result.interrupted, the result then not to be written)
  // when `stop` becomes true: between frames, after meshing, or between
  // the CRF's steps.
  ReconstructResult run(const ScanSource& source, const ProgressCallback& progress,
                        const std::atomic<bool>& stop);

  // Called after each of the CRF's steps (lattice builds, iterations) with
  // (steps done, steps in all).
  void set_crf_progress(ProgressCallback progress) { crf_progress_ = std::move(progress); }

 private:
  // Fusion and meshing into result; false when stopped. The volume and the
  // decoding threads end with it.
  bool fuse_and_mesh(const ScanSource& source, const ProgressCallback& progress, const std::atomic<bool>& stop,
                     ReconstructResult& result);

  engine::vk::Context& context_;
  ReconstructOptions options_;
  ProgressCallback crf_progress_;
};

}  // namespace semfuse::host
