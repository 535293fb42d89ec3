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
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/fusion/tsdf_integrator.h"
#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "host/cli/args.h"
#include "host/pipeline/reconstruction.h"
#include "host/runtime/memory_reuse.h"
#include "host/scan/scan_source.h"

using namespace semfuse;
using namespace semfuse::host;

namespace {

int usage(int code) {
  std::fprintf(code ? stderr : stdout,
               "usage: semfuse-mesh-bench SCAN [--frames START:END:STEP] [--repeat N] [--samples-in-pool]\n"
               "Fuses the selected frames of SCAN once, then times N mesh extractions of the\n"
               "same volume (default: every frame, N = 20).\n");
  return code;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}


}  // namespace

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  std::string frames = "::", repeat_text = "20";
  bool samples_in_pool = false, help = false;
  ArgParser args("semfuse-mesh-bench");
  args.option("--frames", &frames);
  args.option("--repeat", &repeat_text);
  args.flag("--samples-in-pool", &samples_in_pool);
  args.flag("--help", &help);
  int repeat = 0;
  try {
    args.parse(argc, argv, 1);
    if (help) return usage(0);
    if (args.positionals().size() != 1) throw UsageError("semfuse-mesh-bench: expected one SCAN");
    repeat = static_cast<int>(parse_number("--repeat", repeat_text));
    if (repeat < 1) throw UsageError("semfuse-mesh-bench: --repeat must be at least 1");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return usage(2);
  } catch (const std::exception& e) {  // a --repeat that is not a number
    std::fprintf(stderr, "semfuse-mesh-bench: %s\n", e.what());
    return usage(2);
  }
  const std::string scan_path = args.positionals()[0];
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
