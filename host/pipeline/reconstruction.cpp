#include "host/pipeline/reconstruction.h"

#include <chrono>

#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "engine/vk/context.h"
#include "host/scan/frame_prefetcher.h"

namespace semfuse::host {
namespace {

double since_ms(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

Reconstruction::Reconstruction(engine::vk::Context& context, ReconstructOptions options)
    : context_(context), options_(std::move(options)) {
  options_.tsdf.validate();
}

ReconstructResult Reconstruction::run(const ScanSource& source, const ProgressCallback& progress,
                                      const std::atomic<bool>& stop) {
  ReconstructResult result;
  const std::vector<size_t> positions = options_.frames.positions(source.info().frame_count);
  result.frames_total = positions.size();

  engine::SparseVolumeParams vp;
  vp.voxel_size = options_.tsdf.voxel_size;
  vp.max_memory_bytes = options_.max_memory_bytes;
  engine::SparseVolume volume(context_, vp);
  engine::TsdfIntegrator fusion(context_, volume, options_.tsdf);
  // Built before the first frame: creating pipelines compiles shaders (on
  // lavapipe, tens of milliseconds), which belongs to setup, not meshing.
  engine::MarchingCubes mesher(context_, volume);

  result.first_frame_read = std::chrono::steady_clock::now();
  FramePrefetcher prefetcher(source, positions, options_.decode_threads, options_.prefetch_depth);
  size_t done = 0;
  double wait_ms = 0;
  while (auto frame = prefetcher.next(&wait_ms)) {
    if (stop.load()) {
      result.interrupted = true;
      break;
    }
    result.timings.add("decode", frame->decode_ms);
    // gpu_idle: how long fusion (and so the GPU) waited for this frame's
    // decoding; near zero when the decode threads keep ahead.
    result.timings.add("gpu_idle", wait_ms);
    if (!frame->pose_valid) {
      ++result.frames_skipped;
    } else {
      engine::FusionFrame f;
      f.width = frame->width;
      f.height = frame->height;
      f.depth = frame->depth.data();
      f.depth_unit = frame->depth_unit;
      f.rgba = frame->rgba.empty() ? nullptr : frame->rgba.data();
      f.intrinsics = frame->intrinsics;
      f.camera_to_world = frame->camera_to_world;
      const engine::FrameIntegrationStats stats = fusion.integrate(f);
      result.timings.add("integrate", stats.host_ms);
      result.out_of_range_blocks += stats.out_of_range_blocks;
      for (const auto& s : stats.gpu_stages) result.timings.add("gpu_" + s.stage, s.milliseconds);
      ++result.frames_integrated;
    }
    ++done;
    if (progress) progress(done, positions.size());
  }
  if (result.interrupted) return result;

  const auto mesh_start = std::chrono::steady_clock::now();
  engine::MeshExtractionStats mesh_stats;
  result.mesh = mesher.extract(&mesh_stats);
  result.timings.add("mesh", since_ms(mesh_start));
  for (const auto& s : mesh_stats.gpu_stages) result.timings.add("gpu_" + s.stage, s.milliseconds);
  result.live_blocks = volume.live_blocks();
  result.volume_bytes = volume.device_bytes();
  return result;
}

}  // namespace semfuse::host
