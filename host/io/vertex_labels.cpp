#include "host/io/vertex_labels.h"

#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace semfuse::host {

ColorMode parse_color_mode(const std::string& text) {
  if (text == "classes") return ColorMode::classes;
  if (text == "rgb") return ColorMode::rgb;
  throw std::invalid_argument("colour mode '" + text + "': expected 'classes' (the class palette) or 'rgb' (camera colour)");
}

const char* color_mode_name(ColorMode mode) { return mode == ColorMode::rgb ? "rgb" : "classes"; }

void check_labelled_classes(const ClassSet& classes) {
  for (const ClassInfo& c : classes.classes()) {
    if (c.id == kNoClassLabel) {
      throw std::invalid_argument("class set '" + classes.name() + "': class '" + c.name + "' has id " +
                                  std::to_string(kNoClassLabel) +
                                  ", which labelled meshes reserve for vertices without a class; give it another id");
    }
  }
}

void check_labelled_mesh(const engine::TriangleMesh& mesh, const ClassSet& classes) {
  if (mesh.class_count == 0) throw std::invalid_argument("the mesh carries no class confidences (class_count 0)");
  if (mesh.class_count != classes.size()) {
    throw std::invalid_argument("the mesh carries " + std::to_string(mesh.class_count) + " confidences per vertex, the class set '" +
                                classes.name() + "' has " + std::to_string(classes.size()) + " classes");
  }
  const size_t nv = mesh.vertex_count();
  if (mesh.class_confidences.size() != nv * mesh.class_count) {
    throw std::invalid_argument(std::to_string(mesh.class_confidences.size()) + " class confidences for " +
                                std::to_string(nv) + " vertices of " + std::to_string(mesh.class_count) + " classes");
  }
  for (size_t i = 0; i < mesh.class_confidences.size(); ++i) {
    if (!std::isfinite(mesh.class_confidences[i])) {
      throw std::invalid_argument("vertex " + std::to_string(i / mesh.class_count) + ": the confidence of class '" +
                                  classes[i % mesh.class_count].name + "' is not finite");
    }
  }
  check_labelled_classes(classes);
}

VertexLabels label_vertices(const engine::TriangleMesh& mesh, const ClassSet& classes) {
  check_labelled_mesh(mesh, classes);
  const size_t nv = mesh.vertex_count(), nc = mesh.class_count;
  VertexLabels out;
  out.ids.assign(nv, kNoClassLabel);
  out.confidences.assign(nv, 0.0f);
  for (size_t v = 0; v < nv; ++v) {
    const float* c = &mesh.class_confidences[v * nc];
    // Strictly greater: the first of equal maxima wins, and nothing wins
    // unless it is above zero.
    float best = 0.0f;
    size_t best_class = nc;
    for (size_t k = 0; k < nc; ++k) {
      if (c[k] > best) {
        best = c[k];
        best_class = k;
      }
    }
    if (best_class < nc) {
      out.ids[v] = classes[best_class].id;
      out.confidences[v] = best;
    }
  }
  return out;
}

std::vector<uint16_t> triangle_labels(const engine::TriangleMesh& mesh, const std::vector<uint16_t>& ids) {
  if (ids.size() != mesh.vertex_count()) {
    throw std::invalid_argument(std::to_string(ids.size()) + " labels for " + std::to_string(mesh.vertex_count()) + " vertices");
  }
  std::vector<uint16_t> out(mesh.triangle_count());
  for (size_t t = 0; t < out.size(); ++t) {
    const uint32_t* tri = &mesh.indices[3 * t];
    for (int k = 0; k < 3; ++k) {
      if (tri[k] >= ids.size()) {
        throw std::invalid_argument("triangle " + std::to_string(t) + " refers to vertex " + std::to_string(tri[k]) +
                                    " of " + std::to_string(ids.size()));
      }
    }
    const uint16_t a = ids[tri[0]], b = ids[tri[1]], c = ids[tri[2]];
    // Two equal labels are a majority; otherwise the first vertex decides.
    out[t] = (b == c && a != b) ? b : a;
  }
  return out;
}

std::vector<uint8_t> palette_colors(const std::vector<uint16_t>& ids, const ClassSet& classes) {
  std::unordered_map<uint16_t, std::array<uint8_t, 3>> palette;
  for (const ClassInfo& c : classes.classes()) palette.emplace(c.id, c.color);
  palette.emplace(kNoClassLabel, kNoClassColor);  // a class with id 0 keeps its own colour
  std::vector<uint8_t> out(3 * ids.size());
  for (size_t v = 0; v < ids.size(); ++v) {
    const auto it = palette.find(ids[v]);
    if (it == palette.end()) {
      throw std::invalid_argument("vertex " + std::to_string(v) + " has label " + std::to_string(ids[v]) +
                                  ", not a class of the set '" + classes.name() + "'");
    }
    for (int k = 0; k < 3; ++k) out[3 * v + k] = it->second[k];
  }
  return out;
}

}  // namespace semfuse::host
