// semfuse synth --out DIR: a synthetic ScanNet-style scan with exact ground
// truth (host/synth/synthetic_scan.h).
#include <cstdio>
#include <string>

#include "engine/vk/context.h"
#include "host/cli/args.h"
#include "host/cli/commands.h"
#include "host/cli/interrupt.h"
#include "host/cli/progress.h"
#include "host/cli/validation_status.h"
#include "host/synth/synthetic_scan.h"

namespace semfuse::host {
namespace {

constexpr const char* kUsage = R"(usage: semfuse synth --out DIR [options]

Generates a synthetic indoor scan in ScanNet's layout: a procedural room
(walls, floor, ceiling, a door, windows with curtains, pictures and furniture
of all 20 ScanNet benchmark classes, each object an instance) rendered along a
handheld camera path, with Kinect-like depth noise and shaded, textured colour.
Writes DIR/NAME/ with NAME.sens, the ground-truth mesh (NAME_vh_clean_2.ply,
NAME_vh_clean_2.labels.ply), NAME_vh_clean_2.0.010000.segs.json,
NAME.aggregation.json, scannetv2-labels.combined.tsv, and label-filt/ and
instance-filt/ PNGs per frame. Same options and seed, same bytes.

options:
  --out DIR          folder to write the scene folder into (required)
  --name NAME        scene name (default scene0000_00)
  --frames N         number of frames (default 300; ScanNet scans have 1,000-3,000)
  --size WxH         image size (default 640x480; e.g. 160x120 for tests)
  --seed S           random seed for room, path and noise (default 1)
  --no-noise         exact depth (rounded to mm) and noise-free colour
  --jpeg-quality Q   colour JPEG quality 1..100 (default 90)
  --force            replace DIR/NAME if it exists
  --quiet            no progress output
  -h, --help         this help

Environment: SEMFUSE_DEVICE=<index|name> picks the Vulkan device.
)";

void parse_size(const std::string& text, uint32_t& width, uint32_t& height) {
  const size_t x = text.find('x');
  if (x == std::string::npos) throw UsageError("semfuse synth: --size expects WxH, e.g. 640x480, not '" + text + "'");
  width = static_cast<uint32_t>(parse_number("--size", text.substr(0, x)));
  height = static_cast<uint32_t>(parse_number("--size", text.substr(x + 1)));
}

}  // namespace

int synth_command(int argc, char** argv) {
  std::string out, name = "scene0000_00", frames = "300", size = "640x480", seed = "1", jpeg_quality = "90";
  bool no_noise = false, force = false, quiet = false, help = false;
  ArgParser args("semfuse synth");
  args.option("--out", &out);
  args.option("--name", &name);
  args.option("--frames", &frames);
  args.option("--size", &size);
  args.option("--seed", &seed);
  args.option("--jpeg-quality", &jpeg_quality);
  args.flag("--no-noise", &no_noise);
  args.flag("--force", &force);
  args.flag("--quiet", &quiet);
  args.flag("--help", &help);
  args.parse(argc, argv, 2);
  if (help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (!args.positionals().empty()) throw UsageError("semfuse synth: unexpected argument '" + args.positionals()[0] + "'");
  if (out.empty()) throw UsageError("semfuse synth: --out DIR is required (see --help)");

  synth::SynthOptions options;
  options.out_dir = out;
  options.name = name;
  const double frame_count = parse_number("--frames", frames);
  if (frame_count < 1 || frame_count > 100000) throw UsageError("semfuse synth: --frames must be 1 .. 100000");
  options.frames = static_cast<int>(frame_count);
  parse_size(size, options.width, options.height);
  options.seed = static_cast<uint64_t>(parse_number("--seed", seed));
  const double quality = parse_number("--jpeg-quality", jpeg_quality);
  if (quality < 1 || quality > 100) throw UsageError("semfuse synth: --jpeg-quality must be 1 .. 100");
  options.jpeg_quality = static_cast<int>(quality);
  options.sensor_noise = !no_noise;
  options.overwrite = force;

  const std::atomic<bool>& stop = install_interrupt_handler();
  engine::vk::ContextOptions context_options;
  context_options.log_device = !quiet;
  engine::vk::Context context(context_options);
  Progress progress("rendering", quiet);
  options.progress = [&](size_t done, size_t total) { progress.update(done, total); };
  options.interrupted = [&]() { return stop.load(); };
  synth::SynthSummary summary;
  try {
    summary = synth::write_synthetic_scan(context, options);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("semfuse ") + e.what());
  } catch (const std::exception&) {
    if (!stop.load()) throw;
    progress.finish();
    std::fprintf(stderr, "semfuse synth: interrupted; nothing written\n");
    return 130;
  }
  progress.finish();
  if (!quiet) {
    std::fprintf(stderr, "semfuse synth: %zu frames of a room with %zu objects (%zu vertices) -> %s\n", summary.frames,
                 summary.objects, summary.vertices, summary.scene_dir.string().c_str());
  }
  return exit_status_after_validation(context, 0);
}

}  // namespace semfuse::host
