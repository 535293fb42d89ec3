// semfuse-make-analytic-scan: renders an analytic scene (host/simulation/
// analytic_scene.h) along a handheld trajectory into a scan folder that
// semfuse reads, so fusion can be scored against the exact surface.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

#include "engine/util/stopwatch.h"
#include "host/runtime/atomic_file.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/handheld_trajectory.h"
#include "host/simulation/rgbd_renderer.h"
#include "host/simulation/rgbd_scan_writer.h"

namespace fs = std::filesystem;
using namespace semfuse::simulation;

namespace {

constexpr const char* kUsage =
    "usage: semfuse-make-analytic-scan --out DIR [options]\n"
    "Renders an analytic scene along a handheld camera loop and writes a scan folder:\n"
    "frame-NNNNNN.{color.png,depth.png,pose.txt}, intrinsics.K.txt, analytic_scene.json.\n"
    "\n"
    "  --out DIR        output folder (created if missing)\n"
    "  --frames N       number of frames (default 300)\n"
    "  --size WxH       image size (default 640x480)\n"
    "  --hfov DEG       horizontal field of view (default 60)\n"
    "  --noise 0|1      Kinect-like depth noise and holes (default 0: exact depth)\n"
    "  --seed N         trajectory and noise seed (default 1)\n"
    "  --scene NAME     box_room (default) or single_sphere\n"
    "  --force          replace the frames of an existing scan in DIR\n"
    "  --quiet          no progress output\n"
    "  --help           this text\n";

struct Args {
  fs::path out;
  int frames = 300;
  int width = 640, height = 480;
  double hfov = 60.0;
  bool noise = false;
  uint64_t seed = 1;
  std::string scene = "box_room";
  bool force = false;
  bool quiet = false;
};

[[noreturn]] void fail(const std::string& msg) {
  std::fprintf(stderr, "semfuse-make-analytic-scan: %s\n", msg.c_str());
  std::exit(2);
}

long long parse_int(const std::string& opt, const std::string& v, long long lo, long long hi) {
  size_t used = 0;
  long long x = 0;
  try {
    x = std::stoll(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty() || x < lo || x > hi)
    fail(opt + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
  return x;
}

Args parse(int argc, char** argv) {
  Args a;
  bool have_out = false;
  for (int i = 1; i < argc; ++i) {
    const std::string opt = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) fail(opt + " needs a value (see --help)");
      return argv[++i];
    };
    if (opt == "--help" || opt == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (opt == "--out") {
      a.out = value();
      have_out = !a.out.empty();
    } else if (opt == "--frames") {
      a.frames = static_cast<int>(parse_int(opt, value(), 1, 1000000));
    } else if (opt == "--size") {
      const std::string v = value();
      const size_t x = v.find('x');
      if (x == std::string::npos) fail("--size expects WxH, e.g. 640x480, got '" + v + "'");
      a.width = static_cast<int>(parse_int("--size width", v.substr(0, x), 1, 16384));
      a.height = static_cast<int>(parse_int("--size height", v.substr(x + 1), 1, 16384));
    } else if (opt == "--hfov") {
      const std::string v = value();
      char* end = nullptr;
      a.hfov = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(a.hfov > 1.0 && a.hfov < 170.0))
        fail("--hfov expects degrees in (1, 170), got '" + v + "'");
    } else if (opt == "--noise") {
      a.noise = parse_int(opt, value(), 0, 1) == 1;
    } else if (opt == "--seed") {
      const std::string v = value();
      size_t used = 0;
      try {
        a.seed = std::stoull(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (v.empty() || used != v.size() || v[0] == '-') fail("--seed expects a non-negative integer, got '" + v + "'");
    } else if (opt == "--scene") {
      a.scene = value();
    } else if (opt == "--force") {
      a.force = true;
    } else if (opt == "--quiet") {
      a.quiet = true;
    } else {
      fail("unknown argument '" + opt + "' (see --help)");
    }
  }
  if (!have_out) fail("--out DIR is required (see --help)");
  return a;
}

bool is_scan_file(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.rfind("frame-", 0) == 0 || name == "intrinsics.K.txt" || name == "analytic_scene.json";
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  const std::optional<AnalyticScene> scene = AnalyticScene::by_name(args.scene);
  if (!scene) fail("unknown scene '" + args.scene + "' (known: box_room, single_sphere)");

  try {
    std::error_code ec;
    if (fs::exists(args.out, ec) && !fs::is_directory(args.out, ec))
      fail(args.out.string() + " exists and is not a directory");
    fs::create_directories(args.out, ec);
    if (ec) fail(args.out.string() + ": cannot create directory: " + ec.message());
    std::vector<fs::path> old;
    for (const auto& e : fs::directory_iterator(args.out))
      if (is_scan_file(e.path())) old.push_back(e.path());
    if (!old.empty()) {
      if (!args.force) fail(args.out.string() + " already holds a scan (pass --force to replace it)");
      for (const auto& p : old) fs::remove(p);
    }

    const PinholeCamera camera = PinholeCamera::with_fov(args.width, args.height, args.hfov);
    const DepthNoise noise = args.noise ? DepthNoise::kinect_like() : DepthNoise{};
    const auto poses = handheld_trajectory(*scene, args.frames, args.seed);

    // What the folder holds, so a scorer can rebuild the exact scene; then
    // the frames one by one, each file written whole or not at all.
    nlohmann::json meta = {{"scene", args.scene},     {"frames", args.frames}, {"width", args.width},
                           {"height", args.height},   {"hfov_deg", args.hfov}, {"noise", args.noise},
                           {"seed", args.seed},       {"depth_shift", 1000},   {"generator", "semfuse-make-analytic-scan"}};
    semfuse::host::write_file_atomically(args.out / "analytic_scene.json", meta.dump(2) + "\n");
    write_intrinsics(args.out, camera);

    const bool tty = isatty(STDERR_FILENO) != 0;
    const int every = std::max(1, args.frames / 10);
    const semfuse::engine::Stopwatch clock;
    // Frame i is encoded and written on a second thread while frame i + 1
    // renders; files still appear in order and an error stops the run.
    std::future<void> writing;
    auto report = [&](int done) {
      if (args.quiet || !(tty || done % every == 0 || done == args.frames)) return;
      const double secs = clock.elapsed_ms() / 1000.0;
      const double fps = done / std::max(secs, 1e-9);
      std::fprintf(stderr, "%sframe %d/%d  %.1f fps  ETA %.0f s%s", tty ? "\r" : "", done, args.frames, fps,
                   (args.frames - done) / fps, tty && done < args.frames ? "" : "\n");
      std::fflush(stderr);
    };
    for (int i = 0; i < args.frames; ++i) {
      RgbdFrame f = render_rgbd(*scene, camera, poses[static_cast<size_t>(i)], noise,
                                frame_seed(args.seed, static_cast<uint64_t>(i)));
      if (writing.valid()) {
        writing.get();
        report(i);
      }
      writing = std::async(std::launch::async,
                           [&out = args.out, i, frame = std::move(f)]() { write_frame(out, i, frame); });
    }
    writing.get();
    report(args.frames);
    if (!args.quiet) {
      const double secs = clock.elapsed_ms() / 1000.0;
      std::fprintf(stderr, "wrote %d frames of %s (%dx%d, noise %d) to %s in %.1f s\n", args.frames,
                   args.scene.c_str(), args.width, args.height, args.noise ? 1 : 0, args.out.string().c_str(), secs);
    }
  } catch (const std::exception& e) {
    fail(e.what());
  }
  return 0;
}
