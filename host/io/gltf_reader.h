#pragma once
// Reading .glb files back into a TriangleMesh: what write_glb writes (round
// trips are exact) and other glTF 2.0 binaries with triangle meshes, for
// tests and for commands that take a mesh in (a later `semfuse crf IN.glb`).
// Every triangle primitive the default scene shows is gathered into one
// mesh in scene coordinates (node transforms applied). Primitives that share
// their vertex accessors under the same transform share vertices in the
// mesh too, so a labelled .glb (one node per class over one set of vertices,
// gltf_labelled_writer.h) reads back with its vertices once, in order.
// Errors are one std::runtime_error naming the file and what is wrong.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/mesh/triangle_mesh.h"
#include "host/io/vertex_labels.h"

namespace semfuse::host {

// A node of the scene that shows a mesh, in the order the scene is walked
// (depth first, children after their parent).
struct GlbNode {
  std::string name;
  nlohmann::json extras;      // node extras as written; null when absent
  size_t first_triangle = 0;  // its triangles are mesh triangles [first, first + count)
  size_t triangle_count = 0;
};

struct GlbContents {
  // Normals and colours are kept when every primitive has them (NORMAL,
  // COLOR_0 as float, normalized unsigned byte or short; alpha dropped),
  // else left empty.
  engine::TriangleMesh mesh;
  // _LABEL (unsigned byte or short) into labels.ids and _CONFIDENCE (float)
  // into labels.confidences, each kept when every primitive has it.
  VertexLabels labels;
  std::vector<GlbNode> nodes;
  nlohmann::json extras;  // asset.extras as written; null when absent
  std::string generator;  // asset.generator
};

GlbContents read_glb(const std::filesystem::path& path);

}  // namespace semfuse::host
