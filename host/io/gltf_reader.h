#pragma once
// Reading .glb files back into a TriangleMesh: what write_glb writes (round
// trips are exact) and other glTF 2.0 binaries with triangle meshes, for
// tests and for commands that take a mesh in (a later `semfuse crf IN.glb`).
// Every triangle primitive the default scene shows is gathered into one
// mesh in scene coordinates (node transforms applied). Errors are one
// std::runtime_error naming the file and what is wrong.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/mesh/triangle_mesh.h"

namespace semfuse::host {

struct GlbContents {
  // Normals and colours are kept when every primitive has them (NORMAL,
  // COLOR_0 as float, normalized unsigned byte or short; alpha dropped),
  // else left empty.
  engine::TriangleMesh mesh;
  nlohmann::json extras;  // asset.extras as written; null when absent
  std::string generator;  // asset.generator
};

GlbContents read_glb(const std::filesystem::path& path);

}  // namespace semfuse::host
