#pragma once
// ScanNet's 3D ground truth, read and written in ScanNet's own formats:
//
//   <scene>_vh_clean_2.ply                 the annotated mesh (binary PLY:
//                                          float x y z, uchar red green blue
//                                          alpha; list uchar int vertex_indices)
//   <scene>_vh_clean_2.labels.ply          the same vertices and faces plus
//                                          ushort label (nyu40 id), coloured by label
//   <scene>_vh_clean_2.0.010000.segs.json  over-segmentation: one segment id per vertex
//   <scene>.aggregation.json               segment groups = objects, each with
//                                          a raw category label
//   scannetv2-labels.combined.tsv          raw category / label id -> nyu40 id
//                                          (host/scan/scannet_label_map.h)
//
// and composed the way ScanNet's benchmark scripts compose them
// (export_train_mesh_for_evaluation.py): a vertex's instance is the objectId
// + 1 of the group holding its segment (0 = none), its label the nyu40 id of
// that group's raw category (0 = unannotated).
//
// Readers throw ScanError naming the file and what is wrong; writers are
// atomic (temporary name, then rename) and throw std::invalid_argument for
// in-memory data that would make a file ScanNet's scripts cannot read.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "host/scan/scannet_label_map.h"

namespace semfuse::host {

// A mesh as ScanNet's PLYs store it.
struct ScanNetMesh {
  std::vector<float> positions;   // 3 per vertex
  std::vector<uint8_t> colors;    // 4 per vertex (RGBA), or empty when the file has none
  std::vector<uint32_t> indices;  // 3 per triangle

  size_t vertex_count() const { return positions.size() / 3; }
  size_t triangle_count() const { return indices.size() / 3; }
};

struct ScanNetLabeledMesh {
  ScanNetMesh mesh;
  std::vector<uint16_t> labels;  // nyu40 id per vertex
};

// Reads either PLY (ascii or binary little endian). Vertices need x y z
// (float or double); red green blue (alpha) are read when present, alpha
// defaulting to 255; other vertex properties and other elements are skipped.
// Faces must be triangles.
ScanNetMesh read_scannet_mesh_ply(const std::filesystem::path& path);
// Also needs the vertex property `label`.
ScanNetLabeledMesh read_scannet_labels_ply(const std::filesystem::path& path);

// Writes ScanNet's exact vertex and face layout. Empty colours are written grey.
void write_scannet_mesh_ply(const std::filesystem::path& path, const ScanNetMesh& mesh);
// Adds `ushort label`; vertices are coloured by ScanNet's nyu40 palette, as
// ScanNet colours its labels.ply (mesh.colors is not used). Labels must be 0..40.
void write_scannet_labels_ply(const std::filesystem::path& path, const ScanNetMesh& mesh,
                              std::span<const uint16_t> nyu40_labels);

struct ScanNetSegmentation {
  std::string scene_id;  // ScanNet writes "<scene>_vh_clean_2"
  // The segmenter's parameters, as ScanNet stores them (name, value text).
  std::vector<std::pair<std::string, std::string>> params;
  std::vector<uint32_t> seg_indices;  // per vertex

  // scene_id and the parameter values ScanNet documents for its segs.json.
  static ScanNetSegmentation for_scene(const std::string& scene);
};

ScanNetSegmentation read_scannet_segs_json(const std::filesystem::path& path);
void write_scannet_segs_json(const std::filesystem::path& path, const ScanNetSegmentation& segs);

struct ScanNetSegGroup {
  uint32_t id = 0;
  uint32_t object_id = 0;          // instance = object_id + 1
  std::vector<uint32_t> segments;  // segment ids of segs.json
  std::string label;               // raw category (label map's raw_category)
};

struct ScanNetAggregation {
  std::string scene_id;       // "scannet.<scene>"
  std::string app_id;
  std::vector<ScanNetSegGroup> seg_groups;
  std::string segments_file;  // "scannet.<scene>_vh_clean_2.0.010000.segs.json"

  // scene_id, app_id and segments_file filled in for `scene`.
  static ScanNetAggregation for_scene(const std::string& scene);
};

ScanNetAggregation read_scannet_aggregation_json(const std::filesystem::path& path);
void write_scannet_aggregation_json(const std::filesystem::path& path, const ScanNetAggregation& aggregation);

// Names used in composition errors (file paths when the data came from files).
struct AnnotationSources {
  std::string aggregation = "aggregation";
  std::string segmentation = "segmentation";
  std::string label_map = "label map";
};

struct VertexAnnotations {
  std::vector<uint16_t> nyu40_labels;  // per vertex; empty when no label map was given
  std::vector<uint16_t> instances;     // per vertex, objectId + 1, 0 = none
  // Segments listed by more than one group (some of ScanNet's own scenes
  // have them): the last group listing a segment gets it, as ScanNet's
  // export_train_mesh_for_evaluation.py assigns objects in turn.
  size_t shared_segments = 0;
};

// Per-vertex labels and instances from an aggregation over a segmentation.
// ScanError when a segment is in two groups or in no segment of the
// segmentation, an objectId is too large for 16 bits, or (with a label map) a
// group's label is not a raw category of the map.
VertexAnnotations compose_vertex_annotations(const ScanNetAggregation& aggregation,
                                             const ScanNetSegmentation& segmentation,
                                             const ScanNetLabelMap* label_map,
                                             const AnnotationSources& sources = {});

// Where a scan folder keeps (or would keep) each ground-truth file; empty
// paths are files that were not found.
struct ScanNetGroundTruthFiles {
  std::filesystem::path mesh;         // <scene>_vh_clean_2.ply
  std::filesystem::path labels_mesh;  // <scene>_vh_clean_2.labels.ply
  std::filesystem::path segs;         // <scene>_vh_clean_2.0.010000.segs.json
  std::filesystem::path aggregation;  // <scene>.aggregation.json
  std::filesystem::path label_map;    // scannetv2-labels.combined.tsv

  bool any() const;
};

// The paths ScanNet's layout gives each file in `scan_dir` (for writers).
ScanNetGroundTruthFiles scannet_ground_truth_paths(const std::filesystem::path& scan_dir, const std::string& scene);
// The files that exist. The label map is looked for in the scan folder, then
// in its parent and grandparent (ScanNet ships one for the whole data set).
ScanNetGroundTruthFiles find_scannet_ground_truth(const std::filesystem::path& scan_dir, const std::string& scene);

struct ScanNetGroundTruth {
  ScanNetGroundTruthFiles files;  // which files were found (and used)
  ScanNetMesh mesh;
  std::vector<uint16_t> nyu40_labels;  // per vertex; empty when neither labels.ply nor aggregation+segs+tsv exist
  std::vector<uint16_t> instances;     // per vertex objectId + 1 (0 = none); empty without aggregation+segs
  std::vector<uint32_t> segments;      // per vertex segment id; empty without segs.json
};

// Loads what `scan_dir` holds of `scene`'s ground truth. The mesh comes from
// _vh_clean_2.ply (else from the labels.ply); labels from labels.ply, or,
// when it is absent, from aggregation + segs + label map. ScanError when no
// mesh exists, when files disagree (vertex counts or positions of the two
// PLYs, segs vs mesh, a segment in two groups, a label not in the map) or
// when an aggregation comes without its segs.json.
ScanNetGroundTruth load_scannet_ground_truth(const std::filesystem::path& scan_dir, const std::string& scene);

}  // namespace semfuse::host
