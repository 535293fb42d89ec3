// semfuse: RGB-D scans in, labelled meshes out, on any Vulkan device.
#include <cstdio>
#include <exception>

#include "host/cli/commands.h"
#include "host/runtime/memory_reuse.h"

int main(int argc, char** argv) {
  semfuse::host::keep_freed_memory_for_reuse();
  try {
    return semfuse::host::run_semfuse(argc, argv);
  } catch (const std::exception& e) {
    // Scans, files and devices that fail: one line, exit status 1.
    std::fprintf(stderr, "semfuse: %s\n", e.what());
    return 1;
  }
}
