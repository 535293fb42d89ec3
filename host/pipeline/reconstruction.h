#pragma once
// One scan's reconstruction: frames from a ScanSource, decoded ahead on
// worker threads, fused into a fresh sparse volume, meshed. All state lives
// in the object, so one process can reconstruct many scans in turn.

#include <atomic>
#include <chrono>
#include <functional>
#include <string>

#include "engine/fusion/tsdf_integrator.h"
#include "engine/mesh/triangle_mesh.h"
#include "host/pipeline/timings.h"
#include "host/scan/scan_source.h"

namespace semfuse::engine::vk {
class Context;
}

namespace semfuse::host {

struct ReconstructOptions {
  engine::TsdfParams tsdf;
  uint64_t max_memory_bytes = 0;  // 0: the engine's default budget
  FrameSelection frames;
  unsigned decode_threads = 2;
  size_t prefetch_depth = 4;
};

struct ReconstructResult {
  engine::TriangleMesh mesh;
  size_t frames_total = 0;       // frames selected
  size_t frames_integrated = 0;
  size_t frames_skipped = 0;     // invalid poses
  bool interrupted = false;
  uint32_t live_blocks = 0;
  uint64_t out_of_range_blocks = 0;  // blocks beyond the volume's coordinate range, left out
  uint64_t volume_bytes = 0;
  Timings timings;               // per-frame series and one-off stages
  // When the first frame's decoding began: end-to-end times start here, after
  // the volume and the pipelines are set up.
  std::chrono::steady_clock::time_point first_frame_read;
};

// Called after each frame with (frames done, frames total).
using ProgressCallback = std::function<void(size_t, size_t)>;

class Reconstruction {
 public:
  Reconstruction(engine::vk::Context& context, ReconstructOptions options);

  // Stops early (result.interrupted) when `stop` becomes true.
  ReconstructResult run(const ScanSource& source, const ProgressCallback& progress,
                        const std::atomic<bool>& stop);

 private:
  engine::vk::Context& context_;
  ReconstructOptions options_;
};

}  // namespace semfuse::host
