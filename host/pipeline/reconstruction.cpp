#include "host/pipeline/reconstruction.h"

#include <algorithm>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "engine/fusion/semantic_fusion.h"
#include "engine/vk/error.h"
#include "host/crf/crf_memory.h"
#include "host/pipeline/frame_memory.h"
#include "host/pipeline/semantic_input.h"
#include "host/runtime/memory_budget.h"
#include "host/scan/frame_prefetcher.h"
#include "host/segmenters/segmenter_prefetcher.h"

namespace semfuse::host {

engine::FusionFrame fusion_frame_of(const Frame& frame) {
  engine::FusionFrame f;
  f.width = frame.width;
  f.height = frame.height;
  f.depth = frame.depth.data();
  f.depth_unit = frame.depth_unit;
  f.rgba = frame.rgba.empty() ? nullptr : frame.rgba.data();
  f.intrinsics = frame.intrinsics;
  f.camera_to_world = frame.camera_to_world;
  return f;
}

engine::SemanticParams semantic_params_for(const SemanticOptions& semantics) {
  engine::SemanticParams p;
  p.class_count = static_cast<uint32_t>(semantics.classes.size());
  if (const auto wall = semantics.classes.index_of(1)) p.wall_class = static_cast<int32_t>(*wall);
  if (const auto floor = semantics.classes.index_of(2)) p.floor_class = static_cast<int32_t>(*floor);
  p.band_voxels = semantics.band_voxels;
  return p;
}

namespace {

// Notes what a fused frame's depth holds, until a pixel within the depth
// range is seen (in a usual scan, among the first frame's first pixels).
void note_depth(const Frame& frame, const engine::TsdfParams& tsdf, ReconstructResult::DepthSeen& seen) {
  if (seen.in_range) return;
  seen.depth_unit = frame.depth_unit;
  for (const uint16_t raw : frame.depth) {
    if (raw == 0) continue;
    // As the allocation pass takes it: float depth, both ends of the range in.
    const float d = float(raw) * frame.depth_unit;
    seen.min_m = seen.any ? std::min(seen.min_m, d) : d;
    seen.max_m = seen.any ? std::max(seen.max_m, d) : d;
    seen.any = true;
    if (d >= tsdf.depth_min && d <= tsdf.depth_max) {
      seen.in_range = true;
      return;
    }
  }
}

std::string number_text(double v, int precision = 3) {
  std::ostringstream text;
  text.precision(precision);
  text << v;
  return text.str();
}

// Why a mesh may have come out empty, from what the frames held.
std::string empty_mesh_warning(const engine::TsdfParams& tsdf, const ReconstructResult& r) {
  const std::string fused = std::to_string(r.frames_integrated) + " fused frame" + (r.frames_integrated == 1 ? "" : "s");
  if (r.frames_integrated == 0) {
    return "0 vertices: all " + std::to_string(r.frames_total) +
           " selected frames were skipped for invalid poses (inf or NaN, or not rigid)";
  }
  const std::string range = "the depth range (--depth-min .. --depth-max: " + number_text(tsdf.depth_min) + " .. " +
                            number_text(tsdf.depth_max) + " m)";
  if (!r.depth_seen.any) return "0 vertices: the " + fused + " hold no depth (every pixel 0)";
  if (!r.depth_seen.in_range) {
    return "0 vertices: no depth of the " + fused + " lies within " + range + "; it spans " +
           number_text(r.depth_seen.min_m) + " .. " + number_text(r.depth_seen.max_m) + " m at a depth shift of " +
           number_text(1.0 / r.depth_seen.depth_unit, 6) + " units per metre: is the depth shift or the range off?";
  }
  return "0 vertices although the " + fused + " hold depth within " + range +
         ": are the poses right (camera-to-world, in metres)?";
}

}  // namespace

Reconstruction::Reconstruction(engine::vk::Context& context, ReconstructOptions options)
    : context_(context), options_(std::move(options)) {
  options_.tsdf.validate();
}

ReconstructResult Reconstruction::run(const ScanSource& source, const ProgressCallback& progress,
                                      const std::atomic<bool>& stop) {
  ReconstructResult result;
  // The volume, with its semantic state, is gone before the CRF starts, so
  // the two never hold device memory at once.
  if (!fuse_and_mesh(source, progress, stop, result) || stop.load()) {
    result.interrupted = true;
    return result;
  }
  if (options_.semantics && options_.crf && result.mesh.vertex_count() > 0) {
    const engine::Stopwatch crf_clock;
    const CrfMemoryGuard memory(context_, MemoryBudget::for_device(context_, options_.max_memory_bytes), result.mesh);
    engine::DenseCrf crf(context_);
    crf.set_progress([&](uint32_t done, uint32_t total) {
      if (crf_progress_) crf_progress_(done, total);
      return !stop.load();
    });
    result.crf_stats = crf.refine(result.mesh, *options_.crf);
    if (result.crf_stats->interrupted) {
      result.interrupted = true;
      return result;
    }
    result.timings.add("crf", crf_clock.elapsed_ms());
    for (const auto& s : result.crf_stats->gpu_stages) result.timings.add("gpu_" + s.stage, s.milliseconds);
  }
  return result;
}

bool Reconstruction::fuse_and_mesh(const ScanSource& source, const ProgressCallback& progress,
                                   const std::atomic<bool>& stop, ReconstructResult& result) {
  const std::vector<size_t> positions = options_.frames.positions(source.info().frame_count);
  result.frames_total = positions.size();

  // The budget holds the frames in flight first, the volume the rest.
  const MemoryBudget budget = MemoryBudget::for_device(context_, options_.max_memory_bytes);
  const FramesInFlight in_flight = frames_in_flight(source, options_);
  budget.require("the queue of frames in flight", in_flight.bytes(), in_flight.describe(),
                 "raise --max-memory, or decode in turn with fusion (--decode-threads 0) to hold fewer frames");
  result.memory_budget_bytes = budget.bytes();
  result.frames_in_flight_bytes = in_flight.bytes();

  engine::SparseVolumeParams vp;
  vp.voxel_size = options_.tsdf.voxel_size;
  vp.max_memory_bytes = std::max<uint64_t>(1, budget.bytes() - in_flight.bytes());
  vp.budget_text = "the " + engine::vk::mib_text(vp.max_memory_bytes) + " the memory budget of " + budget.describe() +
                   " leaves the volume beside " + engine::vk::mib_text(in_flight.bytes()) + " of frames in flight";
  // The budget covers the blocks' semantic state too, from the first pool on.
  if (options_.semantics) {
    vp.attached_bytes_per_block =
        engine::SemanticFusion::block_bytes_for(semantic_params_for(*options_.semantics)) + engine::kLayerRowBytes;
  }
  engine::SparseVolume volume(context_, vp);
  SemanticOptions* sem = options_.semantics.get();
  std::unique_ptr<engine::SemanticFusion> semantic_fusion;
  std::vector<engine::VoxelLayer*> layers;
  if (sem) {
    if (!sem->segmenter) throw std::invalid_argument("semantic reconstruction without a segmenter");
    semantic_fusion = std::make_unique<engine::SemanticFusion>(context_, volume, semantic_params_for(*sem));
    result.semantic_bytes_per_voxel = semantic_fusion->bytes_per_voxel();
    layers.push_back(semantic_fusion.get());
  }
  engine::TsdfIntegrator fusion(context_, volume, options_.tsdf, layers);
  // Built before the first frame: creating pipelines compiles shaders (on
  // lavapipe, tens of milliseconds), which belongs to setup, not meshing.
  engine::MarchingCubes mesher(context_, volume);
  fusion.set_timing_every(options_.gpu_timings ? 1 : engine::TsdfIntegrator::kDefaultTimingEvery);
  mesher.set_timing(options_.gpu_timings);

  result.since_first_frame.restart();
  FramePrefetcher prefetcher(source, positions, options_.decode_threads, options_.prefetch_depth);
  std::unique_ptr<SegmenterPrefetcher> segmented;
  if (sem) {
    const uint32_t classes = static_cast<uint32_t>(sem->classes.size());
    segmented = std::make_unique<SegmenterPrefetcher>(
        *sem->segmenter, prefetcher, positions, sem->lookahead,
        [sem, classes](SegmentedFrame& s) {
          if (s.frame.pose_valid) s.packed = pack_semantic_input(s.frame, std::move(s.confidences), *sem, classes);
        });
  }
  size_t done = 0;
  while (true) {
    double wait_ms = 0;
    std::optional<Frame> frame;
    std::vector<uint32_t> semantic_records;
    double segment_ms = 0, pack_ms = 0;
    SegmentDetails details;
    if (segmented) {
      std::optional<SegmentedFrame> s = segmented->next(&wait_ms);
      if (!s) break;
      frame = std::move(s->frame);
      semantic_records = std::move(s->packed);
      segment_ms = s->segment_ms;
      pack_ms = s->finish_ms;
      details = std::move(s->details);
    } else {
      frame = prefetcher.next(&wait_ms);
      if (!frame) break;
    }
    if (stop.load()) {
      result.interrupted = true;
      break;
    }
    result.timings.add("decode", frame->decode_ms);
    result.timings.add("registration", frame->registration_ms);
    // gpu_idle: how long fusion (and so the GPU) waited for this frame's
    // decoding (and segmentation); near zero when the workers keep ahead.
    result.timings.add("gpu_idle", wait_ms);
    if (sem) {
      result.timings.add("segment", segment_ms);
      result.timings.add("semantic_pack", pack_ms);
    }
    // The segmenter's own parts of segment_ms (the ONNX sidecar's inference,
    // ipc and convert), one series each.
    for (const auto& [stage, ms] : details.timings_ms) result.timings.add(stage, ms);
    if (!frame->pose_valid) {
      ++result.frames_skipped;
    } else {
      const engine::FusionFrame f = fusion_frame_of(*frame);
      if (sem) {
        // The pass fuses semantics with the geometry (so "integrate" holds
        // both); "semantics" is staging the frame's packed records.
        const auto timed = result.timings.scope("semantics");
        semantic_fusion->stage_packed(semantic_records.data(), f.width, f.height);
      }
      note_depth(*frame, options_.tsdf, result.depth_seen);
      const engine::FrameIntegrationStats stats = fusion.integrate(f);
      result.timings.add("integrate", stats.host_ms);
      result.out_of_range_blocks += stats.out_of_range_blocks;
      for (const auto& s : stats.gpu_stages) result.timings.add("gpu_" + s.stage, s.milliseconds);
      ++result.frames_integrated;
    }
    ++done;
    if (progress) progress(done, positions.size());
  }
  if (result.interrupted) return false;

  engine::MeshExtractionStats mesh_stats;
  {
    const auto timed = result.timings.scope("mesh");
    result.mesh = mesher.extract(layers, &mesh_stats);
    if (sem) result.segmenter_stats = sem->segmenter->stats();
  }
  for (const auto& s : mesh_stats.gpu_stages) result.timings.add("gpu_" + s.stage, s.milliseconds);
  result.live_blocks = volume.live_blocks();
  result.volume_bytes = volume.device_bytes();
  if (result.mesh.vertex_count() == 0) result.warnings.push_back(empty_mesh_warning(options_.tsdf, result));
  if (result.out_of_range_blocks > 0) {
    result.warnings.push_back(std::to_string(result.out_of_range_blocks) +
                              " block visits lay more than 2^20 blocks from the origin and were left out (poses far "
                              "from the origin?)");
  }
  return true;
}

}  // namespace semfuse::host
