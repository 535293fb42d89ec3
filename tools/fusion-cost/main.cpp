// semfuse-fusion-cost: what semantic fusion adds to the geometric fusion of
// a scan, per frame, with everything else out of the way. All selected
// frames are decoded, segmented and packed first (as the reconstruction's
// worker packs them); then each frame is fused into a geometry-only volume
// and into a volume with semantics, and both are timed in wall time, in
// process CPU time and in device time. On a CPU device (lavapipe) the CPU time is the device's work
// and barely moves when other programs load the machine, so it is the
// figure to compare on a shared machine; wall time is what a quiet
// machine would see. Prints medians and the ratio (geometry + semantics) /
// geometry, the cost target of docs/benchmarks.md.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/fusion/semantic_fusion.h"
#include "engine/fusion/tsdf_integrator.h"
#include "engine/map/sparse_volume.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "host/cli/command_line.h"
#include "host/pipeline/reconstruction.h"
#include "host/pipeline/semantic_input.h"
#include "host/runtime/memory_reuse.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/segmenter_factory.h"

using namespace semfuse;
using namespace semfuse::host;

namespace {

double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

struct Sample {
  double wall = 0, cpu = 0;
};

template <typename F>
Sample measure(F&& f) {
  const engine::Stopwatch wall;
  const double c = process_cpu_ms();
  f();
  return {wall.elapsed_ms(), process_cpu_ms() - c};
}

}  // namespace

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  std::string scan_path, spec = "simulated:1", classes = "scannet20", weights = "adaptive", frames = "0:100:1";
  float band = engine::SemanticParams{}.band_voxels;
  CommandLine command_line("semfuse-fusion-cost",
                           "Times the TSDF integration and the semantic integration of each frame of SCAN\n"
                           "(wall and process CPU time), everything decoded and segmented beforehand.");
  CLI::App& app = command_line.app();
  app.add_option("SCAN", scan_path, "the scan whose frames to fuse")->required();
  app.add_option("--semantics", spec, "the 2D source (as for semfuse reconstruct)")->type_name("SPEC");
  app.add_option("--classes", classes, "scannet20, nyu40 or a file")->type_name("SET");
  app.add_option("--weights", weights, "the semantic weights")
      ->type_name("MODE")
      ->check(CLI::IsMember({"adaptive", "naive"}));
  app.add_option("--frames", frames, "which frames to fuse")
      ->option_text("START:END:STEP")
      ->check(parsed_by(FrameSelection::parse));
  app.add_option("--band", band, "the semantic band's half-width in voxels (0: the truncation band)")
      ->type_name("VOXELS")
      ->check(in_range(0.0f, 16.0f));
  if (const std::optional<int> status = command_line.parse(argc, argv)) return *status;
  try {
    const std::unique_ptr<ScanSource> scan = open_scan(scan_path);
    SemanticOptions sem;
    sem.classes = ClassSet::parse(classes);
    sem.naive_weights = weights == "naive";
    sem.band_voxels = band;
    const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(scan_path);
    sem.segmenter = make_segmenter(spec, scan->info(), sem.classes, label_map ? &*label_map : nullptr);
    const uint32_t class_count = static_cast<uint32_t>(sem.classes.size());

    std::vector<Frame> loaded;
    std::vector<std::vector<uint32_t>> packed;
    for (const size_t i : FrameSelection::parse(frames).positions(scan->info().frame_count)) {
      Frame f = scan->read_frame(i);
      if (!f.pose_valid) continue;
      packed.push_back(pack_semantic_input(f, sem.segmenter->segment(f, i), sem, class_count));
      loaded.push_back(std::move(f));
    }
    if (loaded.empty()) throw std::runtime_error(scan_path + ": no frame with a valid pose in " + frames);

    engine::vk::ContextOptions context_options;
    context_options.log_device = false;
    engine::vk::Context context(context_options);
    // Two volumes fed the same frames: one geometry only, one with semantics
    // fused in the same pass. Frames alternate between them, so load on the
    // machine falls on both alike.
    engine::TsdfParams tsdf;
    engine::SparseVolume geometry_volume(context, engine::SparseVolumeParams{});
    engine::TsdfIntegrator geometry(context, geometry_volume, tsdf);
    engine::SparseVolume semantic_volume(context, engine::SparseVolumeParams{});
    engine::SemanticFusion semantic(context, semantic_volume, semantic_params_for(sem));
    engine::TsdfIntegrator semantic_geometry(context, semantic_volume, tsdf, {&semantic});
    // Device time on every frame: it is one of the columns.
    geometry.set_timing_every(1);
    semantic_geometry.set_timing_every(1);

    std::vector<double> geo_wall, geo_cpu, geo_gpu, sem_wall, sem_cpu, sem_gpu, stage_wall, quads, touched_quads;
    // Device time per stage (allocate, assign, integrate, ...), per volume.
    std::map<std::string, std::vector<double>> geo_stages, sem_stages;
    auto note_stages = [](std::map<std::string, std::vector<double>>& into, const engine::FrameIntegrationStats& stats) {
      for (const auto& stage : stats.gpu_stages) into[stage.stage].push_back(stage.milliseconds);
    };
    auto device_ms = [](const engine::FrameIntegrationStats& stats) {
      double ms = 0;
      for (const auto& stage : stats.gpu_stages) ms += stage.milliseconds;
      return ms;
    };
    for (size_t k = 0; k < loaded.size(); ++k) {
      const Frame& frame = loaded[k];
      const engine::FusionFrame f = fusion_frame_of(frame);
      engine::FrameIntegrationStats g_stats, s_stats;
      const Sample g = measure([&] { g_stats = geometry.integrate(f); });
      Sample staging;
      const Sample s = measure([&] {
        staging = measure([&] { semantic.stage_packed(packed[k].data(), frame.width, frame.height); });
        s_stats = semantic_geometry.integrate(f);
      });
      stage_wall.push_back(staging.wall);
      geo_wall.push_back(g.wall);
      geo_cpu.push_back(g.cpu);
      geo_gpu.push_back(device_ms(g_stats));
      sem_wall.push_back(s.wall);
      sem_cpu.push_back(s.cpu);
      sem_gpu.push_back(device_ms(s_stats));
      note_stages(geo_stages, g_stats);
      note_stages(sem_stages, s_stats);
      quads.push_back(s_stats.layer_quads);
      touched_quads.push_back(128.0 * s_stats.touched_blocks);  // 128 quads of 4 voxels a block
    }
    const double gw = median(geo_wall), gc = median(geo_cpu), sw = median(sem_wall), sc = median(sem_cpu);
    char band_voxels[16];
    std::snprintf(band_voxels, sizeof(band_voxels), "%.2g voxels", band);
    const std::string band_name = band > 0 ? band_voxels : "the truncation band";
    std::printf("scan %s, %zu frames %ux%u, %u classes, %s weights, semantic band %s, device %s\n",
                scan_path.c_str(), loaded.size(), loaded[0].width, loaded[0].height, class_count, weights.c_str(),
                band_name.c_str(), context.device_name().c_str());
    std::printf("per frame (median)          wall ms    cpu ms  device ms\n");
    std::printf("  geometry only            %8.2f  %8.2f  %8.2f\n", gw, gc, median(geo_gpu));
    std::printf("  geometry + semantics     %8.2f  %8.2f  %8.2f\n", sw, sc, median(sem_gpu));
    std::printf("  of which staging the records %.2f ms (wall)\n", median(stage_wall));
    std::printf("quads of 4 voxels whose class state a frame changes: %.0f of %.0f (median)\n", median(quads),
                median(touched_quads));
    std::printf("device ms per stage (median of the frames that ran it): geometry / geometry + semantics\n");
    for (const auto& [name, times] : sem_stages) {
      const auto g_times = geo_stages.find(name);
      std::printf("  %-24s %8.2f  %8.2f\n", name.c_str(), g_times == geo_stages.end() ? 0.0 : median(g_times->second),
                  median(times));
    }
    std::printf("ratio (geometry + semantics) / geometry: wall %.2f, cpu %.2f, device %.2f\n", sw / gw, sc / gc,
                median(sem_gpu) / median(geo_gpu));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-fusion-cost: %s\n", e.what());
    return 1;
  }
  return 0;
}
