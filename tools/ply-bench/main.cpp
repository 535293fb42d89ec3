// semfuse-ply-bench: the cost of read_ply alone. Reads MESH.ply (with its
// labels) REPEAT times in one process and prints each call's wall time. The
// first call is the one `semfuse render-labels` pays: it faults in fresh
// memory for everything it decodes; later calls reuse the heap the earlier
// ones freed (host/runtime/memory_reuse.h), so they time the decoding itself.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "host/io/ply_mesh_reader.h"
#include "host/runtime/memory_reuse.h"

namespace {

void usage(std::FILE* out) {
  std::fprintf(out,
               "usage: semfuse-ply-bench MESH.ply [--repeat N]\n"
               "Times read_ply of MESH.ply (labels included) N times (default 1) in this process,\n"
               "one line per call: milliseconds, vertices, faces, labels.\n");
}

}  // namespace

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  if (argc == 2 && std::string(argv[1]) == "--help") {
    usage(stdout);
    return 0;
  }
  const bool repeat_given = argc == 4 && std::string(argv[2]) == "--repeat";
  const int repeat = repeat_given ? std::atoi(argv[3]) : 1;
  if ((argc != 2 && !repeat_given) || repeat < 1) {
    usage(stderr);
    return 2;
  }
  try {
    for (int i = 0; i < repeat; ++i) {
      semfuse::host::VertexLabels labels;
      const auto start = std::chrono::steady_clock::now();
      const semfuse::engine::TriangleMesh mesh = semfuse::host::read_ply(argv[1], &labels);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      std::printf("read_ply %.1f ms: %zu vertices, %zu faces, %zu labels\n", ms, mesh.vertex_count(),
                  mesh.triangle_count(), labels.ids.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-ply-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
