// semfuse-crf-bench: the CRF benchmark (make bench-crf). Builds a synthetic
// labelled room surface of N vertices (floor, four walls and box furniture
// sampled at a spacing that gives N vertices, colours per object, noisy
// fused confidences over 20 classes), then times in one run, on the same
// model: semfuse's GPU mean field (lattice builds included) and the
// single-threaded CPU permutohedral mean field of tests/reference (the
// densecrf stand-in). Prints one JSON object per size.
//
// usage: semfuse-crf-bench [--vertices N[,N...] | --input FOLDER] [--iterations K] [--rounds R]
//                          [--skip-cpu]
//
// "phases" sets the two sides' times side by side, stage by stage, for the
// last round: the lattice builds, then splat, blur, slice and update summed
// over the three kernels and every iteration (the GPU's from its timestamps,
// which add a little to its total; the CPU's from engine::Stopwatch). The GPU
// builds the semantic kernel's cross-group lookups once ("crf lattice
// targets", counted in its build); the CPU repeats them in every slice.
//
// Each side runs R times (default 2), alternately, GPU first; the figures of
// the last round give the ratio, every round's times are under "rounds". The
// first GPU run pays for fresh memory (page faults and the kernel's zeroing,
// costly on virtual machines) while every later run, of either side, reuses
// memory an earlier run freed: in the last round neither side is favoured.
//
// --input takes a real labelled mesh instead: an output folder of
// `semfuse reconstruct --semantics SPEC --export-probs --color rgb`, read as
// `semfuse crf` reads it, with the default parameters (floor prior on the
// class named floor).
//
// semfuse-crf-bench-portable is this program built to need nothing but the C
// library and the Vulkan loader, for a machine with a GPU and none of the
// Debian packages (scripts/device-check.sh); it has no --input.
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <random>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "engine/crf/crf_model.h"
#include "engine/crf/dense_crf.h"
#include "engine/util/stopwatch.h"
#include "engine/vk/context.h"
#if !SEMFUSE_CRF_BENCH_PORTABLE
#include "host/crf/crf_setup.h"
#endif
#include "host/runtime/memory_reuse.h"
#include "tests/reference/crf_reference.h"

using namespace semfuse;

namespace {

struct Box {
  float lo[3], hi[3];
  uint32_t label;
};

// Surface points of axis-aligned boxes (open at the floor) and the room.
engine::TriangleMesh synthetic_room(size_t target, uint32_t seed) {
  const std::vector<Box> boxes = {{{0, 0, 0}, {6, 5, 0}, 1},          {{0, 0, 0}, {6, 0, 2.6f}, 0},
                                  {{0, 5, 0}, {6, 5, 2.6f}, 0},       {{0, 0, 0}, {0, 5, 2.6f}, 0},
                                  {{6, 0, 0}, {6, 5, 2.6f}, 0},       {{1, 1, 0}, {2.6f, 1.8f, 0.75f}, 6},
                                  {{3.5f, 3, 0}, {5.5f, 4.8f, 0.5f}, 3}, {{4, 0.2f, 0}, {4.5f, 0.7f, 0.9f}, 4},
                                  {{0.1f, 3.5f, 0}, {0.6f, 4.9f, 1.9f}, 9}};
  // Area of every box's faces (a flat box is one face).
  auto faces = [](const Box& b) {
    std::vector<std::pair<int, float>> f;  // (fixed axis, value)
    for (int a = 0; a < 3; ++a) {
      if (b.hi[a] - b.lo[a] < 1e-6f) {
        f.push_back({a, b.lo[a]});
      } else {
        if (a != 2) f.push_back({a, b.lo[a]});
        f.push_back({a, b.hi[a]});
      }
    }
    return f;
  };
  double area = 0;
  for (const auto& b : boxes) {
    for (const auto& [a, v] : faces(b)) {
      (void)v;
      const int u = (a + 1) % 3, w = (a + 2) % 3;
      area += double(b.hi[u] - b.lo[u]) * (b.hi[w] - b.lo[w]);
    }
  }
  const float spacing = float(std::sqrt(area / double(target)));
  engine::TriangleMesh mesh;
  mesh.class_count = 20;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  const uint8_t palette[10][3] = {{180, 180, 170}, {120, 90, 60}, {0, 0, 0},     {90, 60, 160}, {200, 40, 40},
                                  {0, 0, 0},       {150, 110, 70}, {0, 0, 0},     {0, 0, 0},     {60, 120, 60}};
  for (const auto& b : boxes) {
    for (const auto& [a, v] : faces(b)) {
      const int ua = (a + 1) % 3, wa = (a + 2) % 3;
      for (float s = b.lo[ua]; s <= b.hi[ua]; s += spacing) {
        for (float t = b.lo[wa]; t <= b.hi[wa]; t += spacing) {
          float p[3];
          p[a] = v;
          p[ua] = s;
          p[wa] = t;
          mesh.positions.insert(mesh.positions.end(), {p[0], p[1], p[2]});
          float n[3] = {0, 0, 0};
          n[a] = v == b.lo[a] ? -1.0f : 1.0f;
          mesh.normals.insert(mesh.normals.end(), {n[0], n[1], n[2]});
          for (int c = 0; c < 3; ++c) mesh.colors.push_back(uint8_t(std::clamp(palette[b.label][c] + 30 * (u01(rng) - 0.5f), 0.0f, 255.0f)));
          std::vector<float> conf(20);
          for (float& x : conf) x = 0.05f * u01(rng);
          const uint32_t lean = u01(rng) < 0.25f ? uint32_t(u01(rng) * 19.99f) : b.label;
          conf[lean] += 0.5f;
          conf[b.label] += 0.35f;
          float sum = 0;
          for (float x : conf) sum += x;
          for (float x : conf) mesh.class_confidences.push_back(x / sum);
          mesh.reliability.push_back(0.2f + 0.4f * u01(rng));
        }
      }
    }
  }
  return mesh;
}

// A labelled mesh read from a folder, with the parameters `semfuse crf`
// would give it.
struct RealMesh {
  engine::TriangleMesh mesh;
  engine::CrfParams params;
};

RealMesh read_real_mesh(const std::string& folder) {
#if SEMFUSE_CRF_BENCH_PORTABLE
  throw std::runtime_error("--input " + folder +
                           ": this portable build reads no files (it links no host library); use semfuse-crf-bench");
#else
  RealMesh real;
  host::LabelledFolder read = host::read_labelled_folder(folder, real.params.lambda_r);
  real.params.floor.floor_class = host::floor_class_index(read.classes);
  real.mesh = std::move(read.mesh);
  return real;
#endif
}


}  // namespace

// Page faults of the whole process so far (both sides allocate their
// lattices fresh, and first-touch faults are costly on virtual machines).
long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// The GPU's stage times grouped as the CPU's phases, and both side by side.
nlohmann::json phase_table(const nlohmann::json& gpu_stages, const reference::LatticeMeanFieldTimes& cpu) {
  auto gpu = [&](std::initializer_list<const char*> names) {
    double sum = 0;
    for (const char* name : names) sum += gpu_stages.value(name, 0.0);
    return sum;
  };
  const double gpu_build = gpu({"crf lattice embed", "crf lattice resolve", "crf lattice fill", "crf lattice targets",
                                "crf lattice neighbors"});
  auto row = [](double g, double c) { return nlohmann::json{{"gpu_ms", g}, {"cpu_ms", c}, {"ratio", g > 0 ? c / g : 0.0}}; };
  return {{"build", row(gpu_build, cpu.embed_ms + cpu.neighbors_ms)},
          {"splat", row(gpu({"crf splat"}), cpu.splat_ms)},
          {"blur", row(gpu({"crf blur"}), cpu.blur_ms)},
          {"slice", row(gpu({"crf slice"}), cpu.slice_ms)},
          {"update", row(gpu({"crf update"}), cpu.update_ms)}};
}

int run(int argc, char** argv) {
  std::vector<size_t> sizes = {300000, 1000000};
  uint32_t iterations = 5;
  std::string input;
  uint32_t rounds = 2;
  bool skip_cpu = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--vertices") && i + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++i]);
      for (std::string item; std::getline(ss, item, ',');) sizes.push_back(std::stoull(item));
    } else if (!std::strcmp(argv[i], "--iterations") && i + 1 < argc) {
      iterations = uint32_t(std::stoul(argv[++i]));
    } else if (!std::strcmp(argv[i], "--input") && i + 1 < argc) {
      input = argv[++i];
    } else if (!std::strcmp(argv[i], "--rounds") && i + 1 < argc) {
      rounds = uint32_t(std::stoul(argv[++i]));
      if (rounds == 0) {
        std::fprintf(stderr, "semfuse-crf-bench: --rounds must be at least 1\n");
        return 2;
      }
    } else if (!std::strcmp(argv[i], "--skip-cpu")) {
      skip_cpu = true;
    } else {
      std::fprintf(stderr,
                   "usage: semfuse-crf-bench [--vertices N[,N...] | --input FOLDER] [--iterations K] [--rounds R] [--skip-cpu]\n");
      return 2;
    }
  }
  // A real mesh replaces the synthetic sizes.
  std::optional<RealMesh> folder;
  if (!input.empty()) {
    folder = read_real_mesh(input);
    sizes = {folder->mesh.vertex_count()};
  }
  engine::vk::Context context;
  engine::DenseCrf crf(context);
  for (size_t target : sizes) {
    const engine::TriangleMesh mesh = folder ? folder->mesh : synthetic_room(target, 1);
    engine::CrfParams params = folder ? folder->params : engine::CrfParams{};
    params.iterations = iterations;
    if (!folder) params.floor.floor_class = 1;
    const engine::Stopwatch model_clock;
    const engine::CrfModel model = engine::build_crf_model(mesh, params);
    const double model_ms = model_clock.elapsed_ms();
    // A warm-up run builds the pipelines, as a long-lived process would have.
    if (&target == &sizes.front()) {
      engine::CrfParams small = params;
      small.iterations = 1;
      engine::TriangleMesh warm = synthetic_room(5000, 2);
      crf.refine(warm, small);
    }
    // The rounds of the header comment; the last one's figures are reported.
    engine::CrfStats stats;
    std::vector<float> gpu;
    nlohmann::json round_times = nlohmann::json::array();
    double gpu_ms = 0, cpu_ms = 0;
    reference::LatticeMeanFieldTimes cpu_times;
    long gpu_faults = 0, cpu_faults = 0;
    size_t same = 0;
    for (uint32_t round = 0; round < rounds; ++round) {
      const long gpu_faults_before = minor_faults();
      {
        const engine::ScopedTimer timer(gpu_ms, engine::ScopedTimer::Mode::store);
        gpu = crf.infer(model, &stats);
      }
      gpu_faults = minor_faults() - gpu_faults_before;
      nlohmann::json times = {{"gpu_ms", gpu_ms}};
      if (!skip_cpu) {
        const long cpu_faults_before = minor_faults();
        const engine::Stopwatch cpu_clock;
        const std::vector<float> cpu = reference::lattice_mean_field(model, nullptr, &cpu_times);
        cpu_ms = cpu_clock.elapsed_ms();
        cpu_faults = minor_faults() - cpu_faults_before;
        times["cpu_ms"] = cpu_ms;
        same = 0;
        const uint32_t C = model.class_count;
        for (size_t v = 0; v < model.vertex_count; ++v) {
          same += std::max_element(&gpu[v * C], &gpu[v * C] + C) - &gpu[v * C] ==
                  std::max_element(&cpu[v * C], &cpu[v * C] + C) - &cpu[v * C];
        }
      }
      round_times.push_back(times);
    }
    nlohmann::json out = {{"mesh", folder ? input : std::string("synthetic room")},
                          {"vertices", model.vertex_count},
                          {"classes", model.class_count},
                          {"iterations", iterations},
                          {"device", context.device_name()},
                          {"model_ms", model_ms},
                          {"rounds", round_times},
                          {"gpu_ms", gpu_ms},
                          {"gpu_build_ms", stats.build_ms},
                          {"gpu_inference_ms", stats.inference_ms},
                          {"gpu_minor_page_faults", gpu_faults},
                          {"lattice_points", {stats.appearance_lattice_points, stats.smoothness_lattice_points,
                                              stats.semantic_lattice_points}},
                          {"lattice_rebuilds", stats.lattice_rebuilds}};
    nlohmann::json stages;
    for (const auto& s : stats.gpu_stages) stages[s.stage] = s.milliseconds;
    out["gpu_stages_ms"] = stages;
    if (!skip_cpu) {
      out["cpu_ms"] = cpu_ms;
      out["cpu_build_ms"] = cpu_times.embed_ms + cpu_times.neighbors_ms;
      out["phases"] = phase_table(stages, cpu_times);
      out["cpu_minor_page_faults"] = cpu_faults;
      out["speedup"] = cpu_ms / gpu_ms;
      out["same_label"] = double(same) / model.vertex_count;
    }
    std::printf("%s\n", out.dump().c_str());
    std::fflush(stdout);
  }
  return 0;
}

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-crf-bench: %s\n", e.what());
    return 1;
  }
}
