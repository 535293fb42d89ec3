#pragma once
// The CRF's host side: its command-line settings, the confusion matrix of
// the semantic kernel from a file, the floor class of a ClassSet, the CRF
// section of report.json, and reading a labelled output folder back in for
// `semfuse crf`.
//
// Confusion files: an eval.json that `semfuse eval` wrote (its
// scannet.confusion counts: rows ground truth, columns predictions; the
// "unknown" column is dropped), or a text file of `true_id predicted_id
// weight` lines (host/segmenters/confusion_matrix.h). Rows are normalised;
// a class without counts keeps an identity row. Without a file the matrix
// is the identity: the semantic kernel then joins only vertices of the same
// argmax class (nothing is assumed about which classes the 2D source
// confuses).
//
// Input folder of `semfuse crf IN -o OUT`: what `semfuse reconstruct
// --semantics ... --export-probs --color rgb` writes: IN/mesh.glb (geometry,
// camera colours), IN/mesh.probs.npy + mesh.probs.json (C(v) and the class
// table), IN/mesh.reliability.npy (W(v); without it W = 1 / lambda_r, so
// eq. 6 keeps C(v)).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/crf/crf_params.h"
#include "engine/crf/dense_crf.h"
#include "engine/mesh/triangle_mesh.h"
#include "host/io/vertex_labels.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

// Row-major C x C, rows normalised. Throws ScanError naming the file.
std::vector<float> load_crf_confusion(const std::filesystem::path& path, const ClassSet& classes);

// Index of the class named "floor", -1 when the set has none.
int32_t floor_class_index(const ClassSet& classes);

// Applies one `name=value` (theta_p, theta_c, theta_n, theta_s, w_a, w_n,
// w_s, lambda_r, floor_distance, iterations); throws std::invalid_argument.
void apply_crf_setting(engine::CrfParams& params, const std::string& setting);
// Applies each of the comma-separated settings of `--crf-set K=V,...`.
void apply_crf_settings(engine::CrfParams& params, const std::string& settings);

// CrfParams for a run over `classes` from the CLI options: the confusion
// file (empty: identity), comma-separated --crf-set settings, and the floor
// prior on the class named "floor" unless switched off. Throws
// std::invalid_argument (ScanError for the file).
engine::CrfParams crf_params_from_options(const ClassSet& classes, const std::string& confusion_file,
                                          const std::string& settings, bool no_floor_prior);

// What a CRF run did: parameters, sizes and the floor prior, the same for
// the same input. This is the "crf" object of a mesh.glb's extras, which
// stay byte-identical from run to run.
nlohmann::json crf_report(const engine::CrfParams& params, const engine::CrfStats& stats,
                          const std::string& confusion_source);

// crf_report plus how long it took (time_ms, gpu_ms): report.json's "crf".
nlohmann::json crf_report_with_timings(const engine::CrfParams& params, const engine::CrfStats& stats,
                                       const std::string& confusion_source);

struct LabelledFolder {
  engine::TriangleMesh mesh;  // with class confidences and reliability
  ClassSet classes = ClassSet::scannet20();
  ColorMode colors = ColorMode::rgb;
  bool had_reliability = false;
  nlohmann::json extras;      // the .glb's asset extras
};

// Throws std::runtime_error naming the file and what is wrong.
LabelledFolder read_labelled_folder(const std::filesystem::path& dir, float lambda_r);

}  // namespace semfuse::host
