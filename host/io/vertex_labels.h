#pragma once
// What makes a mesh a labelled mesh, decided once for every exporter: a
// TriangleMesh whose vertices carry fused class confidences (class_count > 0)
// plus the ClassSet those confidences stand for. From them this module
// derives, per vertex, the label (the ClassSet id of the most confident
// class) and that class's confidence; per triangle, the class whose node it
// joins in the .glb; and the palette colours. The PLY and glTF writers, the
// readers and the probabilities export all go through these functions, so
// the files agree with each other.
//
// Rules:
// - label = id of the argmax class; ties go to the class listed first in the
//   ClassSet; a vertex with no confidence above zero (never observed by the
//   segmenter) gets kNoClassLabel (0, ScanNet's "unannotated") and
//   confidence 0. So 0 cannot also be a class id here: check_labelled_classes
//   refuses such a set.
// - a triangle belongs to the label most of its three vertices have; with
//   three different labels, to its first vertex's (the renderer's provoking
//   vertex, so a label rendered flat from that vertex agrees).
// - palette colour: the class's ClassSet colour; kNoClassColor (black, as
//   ScanNet paints unannotated vertices) for label 0.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/mesh/triangle_mesh.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

inline constexpr uint16_t kNoClassLabel = 0;
inline constexpr std::array<uint8_t, 3> kNoClassColor{0, 0, 0};
// The name exporters give the vertices and triangles without a class.
inline constexpr const char* kNoClassName = "unlabelled";

// How exported vertices are coloured: by class palette (the default) or with
// the camera colour fused into the volume (`--color rgb`).
enum class ColorMode { classes, rgb };
// "classes" or "rgb"; throws std::invalid_argument naming the choices.
ColorMode parse_color_mode(const std::string& text);
const char* color_mode_name(ColorMode mode);

// Per-vertex labels as the files store them. Readers fill a member only when
// the file has that property or attribute (else it stays empty).
struct VertexLabels {
  std::vector<uint16_t> ids;       // ClassSet id of each vertex's class, kNoClassLabel for none
  std::vector<float> confidences;  // that class's fused confidence, 0 for none
};

// Throws std::invalid_argument when a class has id kNoClassLabel (it would be
// indistinguishable from "no class" in every file). Cheap: the CLI calls it
// when it parses --classes, long before the export.
void check_labelled_classes(const ClassSet& classes);

// Throws std::invalid_argument (saying what is wrong) unless `mesh` is a
// labelled mesh for `classes`: class_count == classes.size() > 0,
// class_count confidences per vertex, all finite, and the class ids pass
// check_labelled_classes.
void check_labelled_mesh(const engine::TriangleMesh& mesh, const ClassSet& classes);

// The argmax labels and confidences of every vertex (rules above). Checks
// with check_labelled_mesh first.
VertexLabels label_vertices(const engine::TriangleMesh& mesh, const ClassSet& classes);

// The label of every triangle (majority rule above); one per triangle.
// `ids` holds one label per vertex of `mesh`.
std::vector<uint16_t> triangle_labels(const engine::TriangleMesh& mesh, const std::vector<uint16_t>& ids);

// RGB per vertex (3 bytes each) from the class palette.
std::vector<uint8_t> palette_colors(const std::vector<uint16_t>& ids, const ClassSet& classes);

}  // namespace semfuse::host
