// semfuse-ply-bench: the cost of read_ply alone. Reads MESH.ply (with its
// labels) REPEAT times in one process and prints each call's wall time. The
// first call is the one `semfuse render-labels` pays: it faults in fresh
// memory for everything it decodes; later calls reuse the heap the earlier
// ones freed (host/runtime/memory_reuse.h), so they time the decoding itself.
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "engine/util/stopwatch.h"
#include "host/cli/command_line.h"
#include "host/io/ply_mesh_reader.h"
#include "host/runtime/memory_reuse.h"

int main(int argc, char** argv) {
  using namespace semfuse::host;
  keep_freed_memory_for_reuse();
  std::string mesh_path;
  int repeat = 1;
  CommandLine command_line("semfuse-ply-bench",
                           "Times read_ply of MESH.ply (labels included) N times in this process, one line per\n"
                           "call: milliseconds, vertices, faces, labels.");
  CLI::App& app = command_line.app();
  app.add_option("MESH.ply", mesh_path, "the labelled mesh to read")->required();
  app.add_option("--repeat", repeat, "calls to time")->type_name("N")->check(in_range(1, 100000));
  if (const std::optional<int> status = command_line.parse(argc, argv)) return *status;
  try {
    for (int i = 0; i < repeat; ++i) {
      VertexLabels labels;
      const semfuse::engine::Stopwatch clock;
      const semfuse::engine::TriangleMesh mesh = read_ply(mesh_path, &labels);
      std::printf("read_ply %.1f ms: %zu vertices, %zu faces, %zu labels\n", clock.elapsed_ms(), mesh.vertex_count(),
                  mesh.triangle_count(), labels.ids.size());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-ply-bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
