// semfuse-sidecar-bench MODEL.onnx [--frames N] [--size WxH] [--classes SET]:
// runs an ONNX model through the sidecar (OnnxSegmenter, exactly as
// reconstruct does) on N synthetic frames and prints the median per-frame
// times: inference (session.run inside the sidecar), ipc (the round trip
// minus inference: pipes, framing, the sidecar's copies), convert (input
// resize and normalisation, softmax, class mapping, resize to the frame)
// and their total (median and minimum: on a shared machine the minimum is
// the run least disturbed by other processes). With a near-free model (tests/data/models/bench_*.onnx,
// a 1x1 convolution) this is the sidecar's overhead; docs/benchmarks.md.
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "engine/util/stopwatch.h"
#include "host/runtime/memory_reuse.h"
#include "host/segmenters/onnx_segmenter.h"

using namespace semfuse::host;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  std::string model, classes = "scannet20";
  int frames = 50;
  unsigned width = 640, height = 480;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else if (a == "--size" && i + 1 < argc) {
      if (std::sscanf(argv[++i], "%ux%u", &width, &height) != 2) return 2;
    } else if (a == "--classes" && i + 1 < argc) {
      classes = argv[++i];
    } else if (a == "-h" || a == "--help") {
      std::puts("usage: semfuse-sidecar-bench MODEL.onnx [--frames N] [--size WxH] [--classes SET]");
      return 0;
    } else if (model.empty()) {
      model = a;
    } else {
      std::fprintf(stderr, "semfuse-sidecar-bench: unexpected argument %s\n", a.c_str());
      return 2;
    }
  }
  if (model.empty() || frames < 1) {
    std::fputs("usage: semfuse-sidecar-bench MODEL.onnx [--frames N] [--size WxH] [--classes SET]\n", stderr);
    return 2;
  }
  try {
    const ClassSet set = ClassSet::parse(classes);
    OnnxSegmenter segmenter(model, set);
    Frame frame;
    frame.width = width;
    frame.height = height;
    frame.depth.assign(static_cast<size_t>(width) * height, 2000);
    frame.rgba.resize(frame.depth.size());
    for (size_t p = 0; p < frame.rgba.size(); ++p) frame.rgba[p] = static_cast<uint32_t>(p * 2654435761u) | 0xff000000u;
    std::map<std::string, std::vector<double>> series;
    for (int f = 0; f < frames + 3; ++f) {
      frame.index = static_cast<uint32_t>(f);
      const semfuse::engine::Stopwatch clock;
      ClassConfidences c = segmenter.segment(frame, static_cast<size_t>(f));
      const double total = clock.elapsed_ms();
      const SegmentDetails d = segmenter.take_details();
      if (f < 3) continue;  // warm-up: first runs allocate and let ONNX Runtime settle
      double inference = 0;
      for (const auto& [name, ms] : d.timings_ms) {
        series[name].push_back(ms);
        if (name == "inference") inference = ms;
      }
      series["segment"].push_back(total);
      series["overhead"].push_back(total - inference);
      if (c.width != width || c.height != height) return 3;
    }
    std::printf("%s: %d frames of %ux%u, %zu classes, %s\n", model.c_str(), frames, width, height, set.size(),
                segmenter.sidecar().description().c_str());
    for (const char* name : {"inference", "ipc", "convert", "overhead", "segment"}) {
      const auto& v = series[name];
      std::printf("  %-9s median %7.2f ms  min %7.2f ms\n", name, median(v), v.empty() ? 0.0 : *std::min_element(v.begin(), v.end()));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-sidecar-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
