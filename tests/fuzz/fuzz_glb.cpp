// Binary glTF (host/io/gltf_reader.h): the container, tinygltf's parse and
// semfuse's walk of the scene, accessors and primitives.
#include <stdexcept>

#include "fuzz_support.h"
#include "host/io/gltf_reader.h"
#include "mesh_checks.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.glb", data, size);
  fuzz::expect_clean<std::runtime_error>(path.string(), [&] {
    const host::GlbContents c = host::read_glb(path);
    fuzz::check_mesh(c.mesh, &c.labels, "read_glb");
    for (const host::GlbNode& n : c.nodes) {
      if (n.first_triangle + n.triangle_count > c.mesh.triangle_count()) {
        fuzz::finding("a node's triangles lie past the mesh");
      }
    }
  });
  return 0;
}
