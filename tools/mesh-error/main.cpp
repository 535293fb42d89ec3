// semfuse-mesh-error: how far a mesh lies from the exact surface of the
// analytic scene a scan was rendered from (the scan folder's
// analytic_scene.json names it).
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "host/io/ply_writer.h"
#include "tests/reference/analytic_scene.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 3 || std::string(argv[1]) == "--help") {
    std::fprintf(argc < 3 ? stderr : stdout,
                 "usage: semfuse-mesh-error SCAN MESH.ply [--voxel-size M]\n"
                 "Prints the mean distance of MESH's vertices to the exact surface of SCAN's\n"
                 "analytic scene (SCAN/analytic_scene.json), in metres and voxels, and the share\n"
                 "of vertices within one voxel of it.\n");
    return argc < 3 ? 2 : 0;
  }
  try {
    const fs::path scan = argv[1];
    const fs::path mesh_path = argv[2];
    double voxel = 0.02;
    for (int i = 3; i + 1 < argc; i += 2) {
      if (std::string(argv[i]) == "--voxel-size") voxel = std::stod(argv[i + 1]);
    }
    std::ifstream in(scan / "analytic_scene.json");
    if (!in) throw std::runtime_error((scan / "analytic_scene.json").string() + ": missing (not an analytic scan)");
    const nlohmann::json meta = nlohmann::json::parse(in);
    const std::string name = meta.at("scene").get<std::string>();
    const auto scene = semfuse::reference::AnalyticScene::by_name(name);
    if (!scene) throw std::runtime_error((scan / "analytic_scene.json").string() + ": unknown scene '" + name + "'");
    const semfuse::engine::TriangleMesh mesh = semfuse::host::read_ply(mesh_path);
    double sum = 0.0;
    size_t within = 0;
    const size_t n = mesh.vertex_count();
    for (size_t v = 0; v < n; ++v) {
      const Eigen::Vector3d p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
      const double d = scene->distance_to_surface(p);
      sum += d;
      if (d <= voxel) ++within;
    }
    if (n == 0) throw std::runtime_error(mesh_path.string() + ": no vertices");
    std::printf("%s: %zu vertices, mean distance to the true surface %.4f m = %.3f voxels, %.1f%% within one voxel\n",
                mesh_path.string().c_str(), n, sum / n, sum / n / voxel, 100.0 * within / n);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse-mesh-error: %s\n", e.what());
    return 1;
  }
}
