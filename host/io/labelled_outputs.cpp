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

LabelledOutputWriter::LabelledOutputWriter(const fs::path& out_dir, const engine::TriangleMesh& mesh,
                                           const ClassSet& classes, const LabelledOutputOptions& options, json extras)
    : out_dir_(out_dir),
      mesh_(mesh),
      classes_(classes),
      options_(options),
      extras_(std::move(extras)),
      set_(std::make_unique<AtomicFileSet>()) {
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
  if (!extras_.is_null() && !extras_.is_object()) fail("extras must be a JSON object");
  if (labelled && extras_.is_object() && extras_.contains("classes")) {
    fail("extras already hold a \"classes\" member, which the class table takes");
  }

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) fail("cannot create the folder: " + ec.message());
}

LabelledOutputWriter::~LabelledOutputWriter() = default;

void LabelledOutputWriter::write_ply() {
  files_.ply = out_dir_ / "mesh.ply";
  if (mesh_.class_count > 0) {
    write_labelled_ply(set_->stage(files_.ply), mesh_, classes_, options_.colors);
  } else {
    host::write_ply(set_->stage(files_.ply), mesh_);
  }
}

void LabelledOutputWriter::write_glb() {
  files_.glb = out_dir_ / "mesh.glb";
  if (mesh_.class_count > 0) {
    write_labelled_glb(set_->stage(files_.glb), mesh_, classes_, options_.colors, extras_);
  } else {
    host::write_glb(set_->stage(files_.glb), mesh_, extras_);
  }
}

void LabelledOutputWriter::write_probabilities() {
  if (!options_.export_probs) return;
  files_.probs = out_dir_ / "mesh.probs.npy";
  files_.probs_table = out_dir_ / "mesh.probs.json";
  const fs::path staged_npy = set_->stage(files_.probs);
  write_npy(staged_npy, mesh_.class_confidences, mesh_.vertex_count(), mesh_.class_count, options_.probs_type);
  const json table =
      class_probabilities_table(files_.probs.filename().string(), mesh_.vertex_count(), classes_, options_.probs_type);
  write_file_atomically(set_->stage(files_.probs_table), table.dump(2) + "\n");
  // W(v) beside C(v), so `semfuse crf` can refine the set later (eq. 6).
  if (mesh_.reliability.size() == mesh_.vertex_count()) {
    files_.reliability = out_dir_ / "mesh.reliability.npy";
    write_npy(set_->stage(files_.reliability), mesh_.reliability, mesh_.vertex_count(), 1, NpyFloat::float32);
  }
}

LabelledOutputFiles LabelledOutputWriter::commit() {
  set_->commit();
  return files_;
}

LabelledOutputFiles write_labelled_outputs(const fs::path& out_dir, const engine::TriangleMesh& mesh,
                                           const ClassSet& classes, const LabelledOutputOptions& options,
                                           const json& extras) {
  LabelledOutputWriter writer(out_dir, mesh, classes, options, extras);
  writer.write_ply();
  writer.write_glb();
  writer.write_probabilities();
  return writer.commit();
}

}  // namespace semfuse::host
