// semfuse-mesh-bench: the cost of marching cubes alone. Fuses a scan's frames
// once (default parameters, as `semfuse reconstruct` would), then extracts the
// mesh REPEAT times from the same volume and prints the median and minimum
// wall time of MarchingCubes::extract and of each GPU stage. The first
// extraction is timed apart: it is the one `semfuse reconstruct` pays.
// --samples-in-pool times the path meshing takes for volumes whose TSDF
// samples would not fit one binding (more than 65,535 blocks on lavapipe).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/fusion/tsdf_integrator.h"
#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "host/cli/command_line.h"
#include "host/pipeline/reconstruction.h"
#include "host/runtime/memory_reuse.h"
#include "host/scan/scan_source.h"

using namespace semfuse;
using namespace semfuse::host;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}


}  // namespace

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  std::string scan_path, frames = "::";
  int repeat = 20;
  bool samples_in_pool = false;
  CommandLine command_line("semfuse-mesh-bench",
                           "Fuses the selected frames of SCAN once, then times REPEAT mesh extractions of the\n"
                           "same volume.");
  CLI::App& app = command_line.app();
  app.add_option("SCAN", scan_path, "the scan to fuse")->required();
  app.add_option("--frames", frames, "which frames to fuse")
      ->option_text("START:END:STEP")
      ->check(parsed_by(FrameSelection::parse));
  app.add_option("--repeat", repeat, "mesh extractions to time")->type_name("N")->check(in_range(1, 100000));
  app.add_flag("--samples-in-pool", samples_in_pool,
               "time the path meshing takes when the TSDF samples do not fit one binding (over 65,535 blocks "
               "on lavapipe)");
  if (const std::optional<int> status = command_line.parse(argc, argv)) return *status;
  try {
    const std::unique_ptr<ScanSource> scan = open_scan(scan_path);
    engine::vk::ContextOptions context_options;
    context_options.log_device = false;
    engine::vk::Context context(context_options);
    engine::SparseVolume volume(context, engine::SparseVolumeParams{});
    engine::TsdfIntegrator fusion(context, volume, engine::TsdfParams{});
    size_t fused = 0;
    for (const size_t i : FrameSelection::parse(frames).positions(scan->info().frame_count)) {
      const Frame f = scan->read_frame(i);
      if (!f.pose_valid) continue;
      fusion.integrate(fusion_frame_of(f));
      ++fused;
    }
    if (fused == 0) throw std::runtime_error(scan_path + ": no frame with a valid pose in " + frames);

    engine::MarchingCubes mesher(context, volume, 64ull << 20, samples_in_pool ? 1 : 0);
    mesher.set_timing(true);  // it reports the time per stage
    std::vector<double> wall;
    std::map<std::string, std::vector<double>> stages;
    engine::MeshExtractionStats stats;
    double first_ms = 0;
    for (int r = 0; r <= repeat; ++r) {
      const engine::Stopwatch clock;
      mesher.extract(&stats);
      const double ms = clock.elapsed_ms();
      if (r == 0) {
        first_ms = ms;
        continue;
      }
      wall.push_back(ms);
      std::map<std::string, double> per_call;
      for (const auto& s : stats.gpu_stages) per_call[s.stage] += s.milliseconds;
      for (const auto& [stage, stage_ms] : per_call) stages[stage].push_back(stage_ms);
    }
    std::printf("scan %s: %zu frames fused, %u blocks, %llu vertices, %llu triangles, device %s\n",
                scan_path.c_str(), fused, stats.blocks, static_cast<unsigned long long>(stats.vertices),
                static_cast<unsigned long long>(stats.triangles), context.device_name().c_str());
    std::printf("first extraction %.2f ms; then %d extractions%s:\n", first_ms, repeat,
                samples_in_pool ? " (samples read from the pool)" : "");
    std::printf("  %-22s median %8.2f ms   min %8.2f ms\n", "extract (wall)", median(wall),
                *std::min_element(wall.begin(), wall.end()));
    for (const auto& [stage, ms] : stages) {
      std::printf("  %-22s median %8.2f ms   min %8.2f ms\n", ("gpu " + stage).c_str(), median(ms),
                  *std::min_element(ms.begin(), ms.end()));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-mesh-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
