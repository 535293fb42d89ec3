#include "host/io/labelled_outputs.h"

#include <stdexcept>
#include <string>

#include "host/io/gltf_labelled_writer.h"
#include "host/io/gltf_writer.h"
#include "host/io/mesh_arrays.h"
#include "host/io/ply_writer.h"
#include "host/runtime/atomic_file.h"

namespace semfuse::host {

namespace fs = std::filesystem;
using nlohmann::json;

json class_probabilities_table(const std::string& npy_name, size_t vertices, const ClassSet& classes, NpyFloat type) {
  json columns = json::array();
  for (size_t k = 0; k < classes.size(); ++k) {
    const ClassInfo& c = classes[k];
    columns.push_back({{"column", k}, {"id", c.id}, {"name", c.name}, {"color", {c.color[0], c.color[1], c.color[2]}}});
  }
  return {{"array", npy_name},
          {"dtype", npy_float_name(type)},
          {"shape", {vertices, classes.size()}},
          {"rows", "the vertices of mesh.ply and mesh.glb, in their order"},
          {"values", "the fused class confidences of each vertex, one column per class below"},
          {"label", "the id of the largest column (the first of equal ones); 0 when no column is above zero"},
          {"class_set", classes.name()},
          {"classes", columns}};
}

void write_class_probabilities(const fs::path& npy, const fs::path& table, const engine::TriangleMesh& mesh,
                               const ClassSet& classes, NpyFloat type) {
  try {
    check_labelled_mesh(mesh, classes);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(npy.string() + ": cannot write class probabilities: " + e.what());
  }
  write_npy(npy, mesh.class_confidences, mesh.vertex_count(), mesh.class_count, type);
  write_file_atomically(table, class_probabilities_table(npy.filename().string(), mesh.vertex_count(), classes, type).dump(2) + "\n");
}

LabelledOutputFiles write_labelled_outputs(const fs::path& out_dir, const engine::TriangleMesh& mesh,
                                           const ClassSet& classes, const LabelledOutputOptions& options,
                                           const json& extras) {
  // Everything the writers would refuse, refused here first with the folder
  // named, before any file is started.
  auto fail = [&](const std::string& what) { throw std::runtime_error(out_dir.string() + ": cannot write the mesh: " + what); };
  const bool labelled = mesh.class_count > 0;
  try {
    check_mesh_arrays(mesh);
    if (labelled) check_labelled_mesh(mesh, classes);
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  if (options.export_probs && !labelled) fail("--export-probs needs a mesh with class confidences (semantic fusion)");
  if (!extras.is_null() && !extras.is_object()) fail("extras must be a JSON object");
  if (labelled && extras.is_object() && extras.contains("classes")) {
    fail("extras already hold a \"classes\" member, which the class table takes");
  }

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) fail("cannot create the folder: " + ec.message());

  LabelledOutputFiles files;
  files.ply = out_dir / "mesh.ply";
  files.glb = out_dir / "mesh.glb";
  AtomicFileSet set;
  if (labelled) {
    write_labelled_ply(set.stage(files.ply), mesh, classes, options.colors);
    write_labelled_glb(set.stage(files.glb), mesh, classes, options.colors, extras);
  } else {
    write_ply(set.stage(files.ply), mesh);
    write_glb(set.stage(files.glb), mesh, extras);
  }
  if (options.export_probs) {
    files.probs = out_dir / "mesh.probs.npy";
    files.probs_table = out_dir / "mesh.probs.json";
    const fs::path staged_npy = set.stage(files.probs);
    write_npy(staged_npy, mesh.class_confidences, mesh.vertex_count(), mesh.class_count, options.probs_type);
    write_file_atomically(set.stage(files.probs_table),
                          class_probabilities_table(files.probs.filename().string(), mesh.vertex_count(), classes,
                                                    options.probs_type)
                                  .dump(2) +
                              "\n");
    // W(v) beside C(v), so `semfuse crf` can refine the set later (eq. 6).
    if (mesh.reliability.size() == mesh.vertex_count()) {
      files.reliability = out_dir / "mesh.reliability.npy";
      write_npy(set.stage(files.reliability), mesh.reliability, mesh.vertex_count(), 1, NpyFloat::float32);
    }
  }
  set.commit();
  return files;
}

}  // namespace semfuse::host
