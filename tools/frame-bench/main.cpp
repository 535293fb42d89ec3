// semfuse-frame-bench: a frame's host stages one after another on one
// thread, with nothing running beside them, as reconstruct runs them on its
// decode and segmenter threads: decode (read and decode the frame and the
// annotations its segmenter reads), registration (colour onto depth),
// segment and semantic_pack (confidences to the fusion's packed records).
// Prints each stage's median and range over the frames, in ms. No GPU:
// integration is report.json's (`semfuse reconstruct`).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/util/stopwatch.h"
#include "host/cli/command_line.h"
#include "host/pipeline/reconstruction.h"
#include "host/pipeline/semantic_input.h"
#include "host/runtime/memory_reuse.h"
#include "host/segmenters/segmenter_factory.h"

int main(int argc, char** argv) {
  using namespace semfuse::host;
  keep_freed_memory_for_reuse();
  std::string scan_path, spec = "simulated", frames_text;
  CommandLine command_line("semfuse-frame-bench",
                           "Times the host stages of SCAN's frames one after another on one thread: decode,\n"
                           "registration, segment, semantic_pack; medians and ranges in ms.");
  CLI::App& app = command_line.app();
  app.add_option("SCAN", scan_path, "the scan")->required();
  app.add_option("--semantics", spec, "the segmenter, as reconstruct's --semantics")->type_name("SPEC");
  app.add_option("--frames", frames_text, "which frames, START:END:STEP (default: all)")->type_name("S:E:K");
  if (const std::optional<int> status = command_line.parse(argc, argv)) return *status;
  try {
    const auto scan = open_scan(scan_path);
    const auto label_map = find_scannet_label_map(scan_path);
    SemanticOptions semantics;
    semantics.segmenter = make_segmenter(spec, scan->info(), semantics.classes, label_map ? &*label_map : nullptr);
    const Segmenter::Annotations wanted = semantics.segmenter->annotations_read();
    scan->set_read_annotations(wanted.labels, wanted.instances);
    const uint32_t classes = static_cast<uint32_t>(semantics.classes.size());
    std::map<std::string, std::vector<double>> times;
    for (const size_t i : FrameSelection::parse(frames_text).positions(scan->info().frame_count)) {
      const Frame frame = scan->read_frame(i);
      times["decode"].push_back(frame.decode_ms);
      times["registration"].push_back(frame.registration_ms);
      const semfuse::engine::Stopwatch segment_clock;
      ClassConfidences confidences = semantics.segmenter->segment(frame, i);
      times["segment"].push_back(segment_clock.elapsed_ms());
      const semfuse::engine::Stopwatch pack_clock;
      const std::vector<uint32_t> packed = pack_semantic_input(frame, std::move(confidences), semantics, classes);
      times["semantic_pack"].push_back(pack_clock.elapsed_ms());
    }
    for (const char* stage : {"decode", "registration", "segment", "semantic_pack"}) {
      std::vector<double>& t = times[stage];
      std::sort(t.begin(), t.end());
      std::printf("%-14s median %7.2f ms  (%.2f .. %.2f, %zu frames)\n", stage, t[t.size() / 2], t.front(), t.back(),
                  t.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-frame-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
