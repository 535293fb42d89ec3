// semfuse synth --out DIR: a synthetic ScanNet-style scan with exact ground
// truth (host/synth/synthetic_scan.h).
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "engine/vk/context.h"
#include "host/cli/commands.h"
#include "host/cli/interrupt.h"
#include "host/cli/progress.h"
#include "host/cli/validation_status.h"
#include "host/runtime/output_folder.h"
#include "host/synth/synthetic_scan.h"

namespace semfuse::host {
namespace {

constexpr const char* kAbout = R"(Generates a synthetic indoor scan in ScanNet's layout: a procedural room
(walls, floor, ceiling, a door, windows with curtains, pictures and furniture
of all 20 ScanNet benchmark classes, each object an instance) rendered along a
handheld camera path, with Kinect-like depth noise and shaded, textured colour.
Writes DIR/NAME/ with NAME.sens, the ground-truth mesh (NAME_vh_clean_2.ply,
NAME_vh_clean_2.labels.ply: like ScanNet's, only the surface the frames
observed), NAME_vh_clean_2.0.010000.segs.json, NAME.aggregation.json,
scannetv2-labels.combined.tsv, label-filt/ and instance-filt/ PNGs per frame,
the whole room as NAME_complete.ply and NAME_complete.labels.ply, and
NAME_synth.json (the share of the room observed). As in ScanNet, depth
(640x480) and colour (1296x968, with the label-filt and instance-filt
images) come from two cameras, each with ScanNet's intrinsics scaled to its
size; --size gives one camera both. Same options and seed, same bytes.)";

// "640x480": each side 16 .. 4096 pixels, what write_synthetic_scan renders.
std::pair<uint32_t, uint32_t> parse_image_size(const std::string& text) {
  const size_t x = text.find('x');
  if (x == std::string::npos) throw std::invalid_argument("expects WxH, e.g. 640x480, not '" + text + "'");
  return {parse_whole<uint32_t>(text.substr(0, x), 16, 4096), parse_whole<uint32_t>(text.substr(x + 1), 16, 4096)};
}

// A folder name, not a path: the scene folder is DIR/NAME.
void check_scene_name(const std::string& name) {
  if (name.empty() || name.find('/') != std::string::npos) {
    throw std::invalid_argument("'" + name + "' is not a plain folder name");
  }
}

// The cameras' sizes as the options give them.
struct SizeArgs {
  std::string size;  // both images, one camera (today's --size)
  std::string depth_size = "640x480", color_size = "1296x968";
};

void apply_sizes(const SizeArgs& sizes, synth::SynthOptions& options) {
  if (!sizes.size.empty()) {
    std::tie(options.width, options.height) = parse_image_size(sizes.size);
    options.color_size.reset();
    return;
  }
  std::tie(options.width, options.height) = parse_image_size(sizes.depth_size);
  const auto [w, h] = parse_image_size(sizes.color_size);
  options.color_size = ImageSize{w, h};
}

int write_scan(synth::SynthOptions options, const SizeArgs& sizes, bool quiet) {
  apply_sizes(sizes, options);
  const std::atomic<bool>& stop = install_interrupt_handler();
  // DIR checked, locked and ready to be written before any work.
  const std::unique_ptr<OutputFolder> folder = synth::open_synthetic_scan_folder(options);
  engine::vk::ContextOptions context_options;
  context_options.log_device = !quiet;
  engine::vk::Context context(context_options);
  Progress progress("rendering", quiet);
  options.progress = [&](size_t done, size_t total) { progress.update(done, total); };
  options.interrupted = [&]() { return stop.load(); };
  synth::SynthSummary summary;
  try {
    summary = synth::write_synthetic_scan(context, options, *folder);
  } catch (const std::exception&) {
    if (!stop.load()) throw;
    progress.finish();
    std::fprintf(stderr, "semfuse synth: interrupted; nothing written\n");
    return 130;
  }
  progress.finish();
  if (!quiet) {
    std::fprintf(stderr, "semfuse synth: %zu frames of a room with %zu objects (%zu vertices) -> %s\n", summary.frames,
                 summary.objects, summary.complete_vertices, summary.scene_dir.string().c_str());
    std::fprintf(stderr,
                 "semfuse synth: the frames observed %.1f%% of the room's surface (%.1f of %.1f m2): %zu vertices, "
                 "%zu objects in the ground truth\n",
                 100.0 * summary.observed_area_share(), summary.observed_area_m2, summary.complete_area_m2,
                 summary.vertices, summary.objects_observed);
  }
  return exit_status_after_validation(context, 0);
}

}  // namespace

void add_synth_command(CommandLine& semfuse) {
  struct Args {
    synth::SynthOptions options;
    std::string out;
    SizeArgs sizes;
    bool no_noise = false, quiet = false;
  };
  auto args = std::make_shared<Args>();
  synth::SynthOptions& o = args->options;
  CLI::App& cmd =
      semfuse.add_command("synth", "write a synthetic ScanNet-style scan with exact ground truth", kAbout, [args] {
        args->options.out_dir = args->out;
        args->options.sensor_noise = !args->no_noise;
        return write_scan(args->options, args->sizes, args->quiet);
      });
  cmd.footer("Environment: SEMFUSE_DEVICE=<index|name> picks the Vulkan device.");
  cmd.add_option("--out", args->out, "folder to write the scene folder into")->type_name("DIR")->required();
  cmd.add_option("--name", o.name, "scene name")->type_name("NAME")->check(parsed_by(check_scene_name));
  cmd.add_option("--frames", o.frames, "number of frames (ScanNet scans have 1,000-3,000)")
      ->type_name("N")
      ->check(in_range(1, 100000));
  cmd.add_option("--frame-step", o.frame_step, "write every K-th frame of a path --frames x K long")
      ->type_name("K")
      ->check(in_range(1, 1000));
  const auto size_check = parsed_by([](const std::string& text) { parse_image_size(text); }, "16 .. 4096 a side");
  CLI::Option* depth_size =
      cmd.add_option("--depth-size", args->sizes.depth_size, "depth image size (ScanNet's depth camera)")
          ->type_name("WxH")
          ->check(size_check);
  CLI::Option* color_size = cmd.add_option("--color-size", args->sizes.color_size,
                                           "colour image size, also of label-filt and instance-filt (ScanNet's colour camera)")
                                ->type_name("WxH")
                                ->check(size_check);
  cmd.add_option("--size", args->sizes.size, "one camera for depth and colour at this size, e.g. 160x120 for tests")
      ->type_name("WxH")
      ->check(size_check)
      ->excludes(depth_size)
      ->excludes(color_size);
  cmd.add_option("--seed", o.seed, "random seed for room, path and noise")
      ->type_name("S")
      ->check(whole_number<uint64_t>());
  cmd.add_flag("--no-noise", args->no_noise, "exact depth (rounded to mm) and noise-free colour");
  cmd.add_option("--jpeg-quality", o.jpeg_quality, "colour JPEG quality")->type_name("Q")->check(in_range(1, 100));
  cmd.add_flag("--force", o.overwrite, "replace DIR/NAME if it exists");
  cmd.add_flag("--quiet", args->quiet, "no progress output");
}

}  // namespace semfuse::host
