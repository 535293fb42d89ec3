// semfuse crf IN -o OUT: the fully connected CRF (seed 002, eq. 5-11) on an
// existing labelled output folder (host/crf/crf_setup.h: what IN holds),
// written to OUT as `reconstruct` writes a labelled mesh, probabilities
// included, plus OUT/report.json with the CRF's time, iterations and
// lattice sizes.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "engine/crf/dense_crf.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "host/cli/args.h"
#include "host/cli/commands.h"
#include "host/cli/interrupt.h"
#include "host/cli/progress.h"
#include "host/cli/validation_status.h"
#include "host/crf/crf_setup.h"
#include "host/io/atomic_file.h"
#include "host/io/labelled_outputs.h"
#include "host/runtime/peak_memory.h"
#include "host/version.h"

namespace semfuse::host {
namespace {

constexpr const char* kUsage = R"(usage: semfuse crf IN -o OUT [options]

Refines the labels of IN, an output folder of `semfuse reconstruct
--semantics SPEC --export-probs --color rgb` (mesh.glb, mesh.probs.npy,
mesh.probs.json, mesh.reliability.npy), with the fully connected CRF of
seed 002 on the GPU, and writes OUT/mesh.ply, mesh.glb, mesh.probs.npy,
mesh.probs.json, mesh.reliability.npy and report.json.

options:
  -o, --output DIR       output folder (created if needed; may not be IN)
  --crf-confusion FILE   the semantic kernel's confusion matrix: an eval.json of `semfuse eval` or
                         `true_id predicted_id weight` lines (default: the identity)
  --crf-set K=V,...      theta_p theta_c theta_n theta_s w_a w_n w_s lambda_r floor_distance
                         iterations (defaults 0.1 0.1 0.1 0.3 10 10 3 1.5 0.1 5)
  --no-floor-prior       no RANSAC floor plane (default: on when the classes have a floor)
  --quiet                no summary line
  -h, --help             this help
)";

}  // namespace

int crf_command(int argc, char** argv) {
  const engine::Stopwatch read_clock;
  std::string output, confusion, settings;
  bool quiet = false, help = false, no_floor_prior = false;
  ArgParser args("semfuse crf");
  args.option("--output", &output);
  args.option("--crf-confusion", &confusion);
  args.option("--crf-set", &settings);
  args.flag("--no-floor-prior", &no_floor_prior);
  args.flag("--quiet", &quiet);
  args.flag("--help", &help);
  args.parse(argc, argv, 2);
  if (help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (args.positionals().size() != 1) throw UsageError("semfuse crf: expected one IN folder (see --help)");
  if (output.empty()) throw UsageError("semfuse crf: -o OUT is required (see --help)");
  const std::filesystem::path in = args.positionals()[0], out = output;
  if (std::filesystem::exists(out) && std::filesystem::exists(in) && std::filesystem::equivalent(in, out)) {
    throw UsageError("semfuse crf: OUT must differ from IN");
  }
  engine::CrfParams probe;
  try {
    for (size_t s = 0, e; s < settings.size(); s = e + 1) {
      e = std::min(settings.find(',', s), settings.size());
      if (e > s) apply_crf_setting(probe, settings.substr(s, e - s));
    }
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("semfuse crf: ") + e.what());
  }
  LabelledFolder folder = read_labelled_folder(in, probe.lambda_r);
  engine::CrfParams params;
  try {
    params = crf_params_from_options(folder.classes, confusion, settings, no_floor_prior);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("semfuse crf: ") + e.what());
  }
  const double read_ms = read_clock.elapsed_ms();

  const std::atomic<bool>& stop = install_interrupt_handler();
  engine::vk::ContextOptions context_options;
  context_options.log_device = !quiet;
  engine::vk::Context context(context_options);
  engine::DenseCrf crf(context);
  Progress progress("CRF", quiet, "steps", "steps/s");
  crf.set_progress([&](uint32_t done, uint32_t total) {
    progress.update(done, total);
    return !stop.load();
  });
  const engine::CrfStats stats = crf.refine(folder.mesh, params);
  progress.finish();
  if (stats.interrupted) {
    std::fprintf(stderr, "semfuse crf: interrupted; nothing written to %s\n", out.string().c_str());
    return 130;
  }

  const std::string confusion_source = confusion.empty() ? "identity" : confusion;
  const nlohmann::json report_crf = crf_report(params, stats, confusion_source);
  nlohmann::json extras = folder.extras.is_object() ? folder.extras : nlohmann::json::object();
  if (extras.contains("semantics") && extras["semantics"].is_object()) extras["semantics"]["crf"] = report_crf;
  extras.erase("classes");  // write_labelled_glb adds the class table again
  LabelledOutputOptions options;
  options.colors = folder.colors;
  options.export_probs = true;
  double write_ms = 0.0;
  {
    const engine::ScopedTimer timer(write_ms, engine::ScopedTimer::Mode::store);
    std::filesystem::create_directories(out);
    write_labelled_outputs(out, folder.mesh, folder.classes, options, extras);
  }

  nlohmann::json report;
  report["semfuse_version"] = kVersion;
  report["input"] = std::filesystem::absolute(in).string();
  report["device"] = context.device_name();
  report["reliability"] = folder.had_reliability ? "mesh.reliability.npy" : "none (W = 1 / lambda_r)";
  report["mesh"] = {{"vertices", folder.mesh.vertex_count()}, {"triangles", folder.mesh.triangle_count()}};
  report["crf"] = crf_report_with_timings(params, stats, confusion_source);
  report["timings_ms"] = {{"read", read_ms}, {"crf", stats.total_ms}, {"write", write_ms}};
  report["memory"] = peak_memory_report(context);
  write_file_atomically(out / "report.json", report.dump(2) + "\n");
  if (!quiet) {
    std::fprintf(stderr, "semfuse crf: %zu vertices, %u iterations, %llu lattice points, %.0f ms -> %s\n",
                 folder.mesh.vertex_count(), stats.iterations, static_cast<unsigned long long>(stats.lattice_points()),
                 stats.total_ms, (out / "mesh.glb").string().c_str());
  }
  return exit_status_after_validation(context, 0);
}

}  // namespace semfuse::host
