#pragma once
// The mesh files a reconstruction leaves in its output folder, labelled or
// not, written as one set: OUT/mesh.ply, OUT/mesh.glb and, on request, the
// per-vertex class distribution OUT/mesh.probs.npy with its class table
// OUT/mesh.probs.json. Every file is staged under a ".partial" name and the
// set is renamed into place only when all are complete, so an error leaves
// none of them (and earlier files of the same names untouched).
//
// A mesh with class confidences (class_count > 0) is written labelled
// (write_labelled_ply, write_labelled_glb); one without is written exactly
// as write_ply and write_glb write it, byte for byte. LabelledOutputWriter
// writes the set file by file, for a caller that times the files apart;
// write_labelled_outputs writes it in one call.
//
// mesh.probs.npy: float32 (or float16) N x C, C order: row v is vertex v of
// mesh.ply and mesh.glb, column k is class k of the table, the fused
// confidences C(v) as the mesh carries them. mesh.probs.json names the array,
// its dtype and shape, and lists the classes (column, id, name, colour).
// mesh.reliability.npy (with probs, for meshes that carry W(v)): float32
// N x 1, each vertex's mean fused reliability, the CRF's eq. 6 input.

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "engine/mesh/triangle_mesh.h"
#include "host/io/npy_writer.h"
#include "host/io/vertex_labels.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

struct LabelledOutputOptions {
  ColorMode colors = ColorMode::classes;  // --color
  bool export_probs = false;              // --export-probs
  NpyFloat probs_type = NpyFloat::float32;
};

// What write_labelled_outputs wrote; probs and probs_table are empty
// without export_probs.
struct LabelledOutputFiles {
  std::filesystem::path ply, glb, probs, probs_table;
  std::filesystem::path reliability;  // mesh.reliability.npy, with probs when the mesh has W(v)
};

class AtomicFileSet;

// The set for `out_dir` (created when missing), staged file by file: each
// write_* stages one part, commit() puts every staged file in place at once;
// a writer dropped before commit() leaves none of them. `extras` (a JSON
// object or null: the run's parameters) goes into the .glb's asset extras,
// where a labelled mesh adds its class table. The constructor refuses, with
// std::runtime_error naming the folder, a mesh that is inconsistent or
// (with classes) not a labelled mesh for `classes`, export_probs on a mesh
// without class confidences, and bad extras, before any file is started;
// the writes throw it naming the file for an I/O error. The mesh must
// outlive the writer.
class LabelledOutputWriter {
 public:
  LabelledOutputWriter(const std::filesystem::path& out_dir, const engine::TriangleMesh& mesh, const ClassSet& classes,
                       const LabelledOutputOptions& options, nlohmann::json extras = nullptr);
  ~LabelledOutputWriter();
  LabelledOutputWriter(const LabelledOutputWriter&) = delete;
  LabelledOutputWriter& operator=(const LabelledOutputWriter&) = delete;

  void write_ply();
  void write_glb();
  // mesh.probs.npy, mesh.probs.json and mesh.reliability.npy where the mesh
  // has W(v); nothing without export_probs.
  void write_probabilities();
  LabelledOutputFiles commit();

 private:
  std::filesystem::path out_dir_;
  const engine::TriangleMesh& mesh_;
  ClassSet classes_;
  LabelledOutputOptions options_;
  nlohmann::json extras_;
  std::unique_ptr<AtomicFileSet> set_;
  LabelledOutputFiles files_;
};

// The whole set in one call: write_ply, write_glb, write_probabilities and
// commit of a LabelledOutputWriter.
LabelledOutputFiles write_labelled_outputs(const std::filesystem::path& out_dir, const engine::TriangleMesh& mesh,
                                           const ClassSet& classes, const LabelledOutputOptions& options,
                                           const nlohmann::json& extras = nullptr);

// The probabilities alone: `npy` as above, `table` the JSON beside it (its
// "array" member names `npy` by file name). Throws std::runtime_error naming
// the file.
void write_class_probabilities(const std::filesystem::path& npy, const std::filesystem::path& table,
                               const engine::TriangleMesh& mesh, const ClassSet& classes,
                               NpyFloat type = NpyFloat::float32);

// The JSON written beside the array, for an N-vertex mesh.
nlohmann::json class_probabilities_table(const std::string& npy_name, size_t vertices, const ClassSet& classes,
                                         NpyFloat type);

}  // namespace semfuse::host
