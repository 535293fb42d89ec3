// semfuse-mesh-error: how far a mesh lies from a scan's true surface: the
// exact surface of the analytic scene an analytic scan was rendered from
// (its analytic_scene.json names it), or the ground-truth mesh of a ScanNet
// scene folder (<scene>_vh_clean_2.ply, as `semfuse synth` writes).
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>

#include "host/io/ply_mesh_reader.h"
#include "host/scan/scannet_annotations.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/mesh_distance.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 3 || std::string(argv[1]) == "--help") {
    std::fprintf(argc < 3 ? stderr : stdout,
                 "usage: semfuse-mesh-error SCAN MESH.ply [--voxel-size M]\n"
                 "Prints the mean distance of MESH's vertices to SCAN's true surface, in metres\n"
                 "and voxels, and the share of vertices within one voxel of it. The surface is\n"
                 "SCAN/analytic_scene.json's exact scene, or else the ground-truth mesh\n"
                 "SCAN/<folder name>_vh_clean_2.ply of a ScanNet scene folder.\n");
    return argc < 3 ? 2 : 0;
  }
  try {
    const fs::path scan = argv[1];
    const fs::path mesh_path = argv[2];
    double voxel = 0.02;
    for (int i = 3; i + 1 < argc; i += 2) {
      if (std::string(argv[i]) == "--voxel-size") voxel = std::stod(argv[i + 1]);
    }
    std::function<double(const Eigen::Vector3d&)> distance;
    std::unique_ptr<semfuse::simulation::TriangleMeshDistance> truth_mesh;
    std::optional<semfuse::simulation::AnalyticScene> scene;
    if (fs::exists(scan / "analytic_scene.json")) {
      std::ifstream in(scan / "analytic_scene.json");
      const nlohmann::json meta = nlohmann::json::parse(in);
      const std::string name = meta.at("scene").get<std::string>();
      scene = semfuse::simulation::AnalyticScene::by_name(name);
      if (!scene) throw std::runtime_error((scan / "analytic_scene.json").string() + ": unknown scene '" + name + "'");
      distance = [&](const Eigen::Vector3d& p) { return scene->distance_to_surface(p); };
    } else {
      const std::string scene_name = fs::absolute(scan).lexically_normal().filename().string();
      const fs::path gt = scan / (scene_name + "_vh_clean_2.ply");
      if (!fs::exists(gt)) {
        throw std::runtime_error(scan.string() + ": neither analytic_scene.json nor " + gt.filename().string() +
                                 " (no true surface to compare with)");
      }
      const semfuse::host::ScanNetMesh truth = semfuse::host::read_scannet_mesh_ply(gt);
      truth_mesh = std::make_unique<semfuse::simulation::TriangleMeshDistance>(truth.positions, truth.indices, 0.1);
      // Beyond 10 voxels a vertex counts as 10 voxels off: the grid search stays local.
      distance = [&](const Eigen::Vector3d& p) { return truth_mesh->distance(p, 10.0 * voxel); };
    }
    const semfuse::engine::TriangleMesh mesh = semfuse::host::read_ply(mesh_path);
    double sum = 0.0;
    size_t within = 0;
    const size_t n = mesh.vertex_count();
    for (size_t v = 0; v < n; ++v) {
      const Eigen::Vector3d p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
      const double d = distance(p);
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
