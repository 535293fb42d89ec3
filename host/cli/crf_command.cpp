// semfuse crf IN -o OUT: the fully connected CRF (seed 002, eq. 5-11) on an
// existing labelled output folder (host/crf/crf_setup.h: what IN holds),
// written to OUT as `reconstruct` writes a labelled mesh, probabilities
// included, plus OUT/report.json with the CRF's time, iterations and
// lattice sizes.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>

#include "engine/crf/dense_crf.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#include "host/cli/commands.h"
#include "host/cli/crf_options.h"
#include "host/cli/interrupt.h"
#include "host/cli/output_sets.h"
#include "host/cli/progress.h"
#include "host/cli/validation_status.h"
#include "host/crf/crf_memory.h"
#include "host/crf/crf_setup.h"
#include "host/io/labelled_outputs.h"
#include "host/runtime/atomic_file.h"
#include "host/runtime/folder_lock.h"
#include "host/runtime/memory_budget.h"
#include "host/runtime/output_folder.h"
#include "host/runtime/peak_memory.h"
#include "host/version.h"

namespace semfuse::host {
namespace {

constexpr const char* kAbout = R"(Refines the labels of IN, an output folder of `semfuse reconstruct
--semantics SPEC --export-probs --color rgb` (mesh.glb, mesh.probs.npy,
mesh.probs.json, mesh.reliability.npy), with the fully connected CRF of
seed 002 on the GPU, and writes OUT/mesh.ply, mesh.glb, mesh.probs.npy,
mesh.probs.json, mesh.reliability.npy and report.json.)";

struct CrfArgs {
  std::string in, out;
  CrfOptions crf;
  std::string max_memory;
  bool quiet = false;
};

int refine_folder(const CrfArgs& args) {
  const std::filesystem::path in = args.in, out = args.out;
  const bool quiet = args.quiet;
  if (std::filesystem::exists(out) && std::filesystem::exists(in) && std::filesystem::equivalent(in, out)) {
    throw UsageError("OUT must differ from IN");
  }
  const std::atomic<bool>& stop = install_interrupt_handler();
  // OUT checked, locked and ready to be written before any work; IN held
  // against a run that would rewrite it while it is read (a missing IN is
  // reported by its reader).
  OutputFolder output(out, mesh_folder_outputs("semfuse crf"));
  std::optional<FolderLock> reading;
  if (std::filesystem::is_directory(in)) reading.emplace(in, FolderLock::Mode::shared);
  const engine::Stopwatch read_clock;
  // lambda_r is needed to read the folder (W = 1 / lambda_r without a reliability file).
  engine::CrfParams probe;
  apply_crf_settings(probe, args.crf.settings);
  LabelledFolder folder = read_labelled_folder(in, probe.lambda_r);
  const engine::CrfParams params = args.crf.params_for(folder.classes);
  const double read_ms = read_clock.elapsed_ms();

  engine::vk::ContextOptions context_options;
  context_options.log_device = !quiet;
  engine::vk::Context context(context_options);
  const MemoryBudget budget =
      MemoryBudget::for_device(context, args.max_memory.empty() ? 0 : parse_memory_size(args.max_memory));
  std::optional<CrfMemoryGuard> memory(std::in_place, context, budget, folder.mesh);
  engine::DenseCrf crf(context);
  Progress progress("CRF", quiet, "steps", "steps/s");
  crf.set_progress([&](uint32_t done, uint32_t total) {
    progress.update(done, total);
    return !stop.load();
  });
  const engine::CrfStats stats = crf.refine(folder.mesh, params);
  memory.reset();
  progress.finish();
  if (stats.interrupted) {
    std::fprintf(stderr, "semfuse crf: interrupted; nothing written to %s\n", out.string().c_str());
    return 130;
  }

  const std::string confusion_source = args.crf.confusion_source();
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
    write_labelled_outputs(output.staging(), folder.mesh, folder.classes, options, extras);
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
  report["memory"]["budget_bytes"] = budget.bytes();
  write_file_atomically(output.staged("report.json"), report.dump(2) + "\n");
  if (!output.publish([&] { return stop.load(); })) {
    std::fprintf(stderr, "semfuse crf: interrupted; nothing written to %s\n", out.string().c_str());
    return 130;
  }
  if (!quiet) {
    std::fprintf(stderr, "semfuse crf: %zu vertices, %u iterations, %llu lattice points, %.0f ms -> %s\n",
                 folder.mesh.vertex_count(), stats.iterations, static_cast<unsigned long long>(stats.lattice_points()),
                 stats.total_ms, (out / "mesh.glb").string().c_str());
  }
  return exit_status_after_validation(context, 0);
}

}  // namespace

void add_crf_command(CommandLine& semfuse) {
  auto args = std::make_shared<CrfArgs>();
  CLI::App& cmd = semfuse.add_command("crf", "refine a labelled output folder with the fully connected CRF (GPU)",
                                      kAbout, [args] { return refine_folder(*args); });
  cmd.footer("Environment: SEMFUSE_DEVICE=<index|name> picks the Vulkan device.");
  cmd.add_option("IN", args->in, "the output folder to refine")->required();
  cmd.add_option("-o,--output", args->out, "output folder, created if needed; not IN")->type_name("OUT")->required();
  add_crf_options(cmd, args->crf);
  add_max_memory_option(cmd, args->max_memory);
  cmd.add_flag("--quiet", args->quiet, "no summary line");
}

}  // namespace semfuse::host
