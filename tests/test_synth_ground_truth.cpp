// The ground truth `semfuse synth` writes holds what the scan observed
// (host/synth/observed_surface.h): on a tiny scene rendered with triangle
// ids, hidden, out-of-range, out-of-view and sensor-dropped triangles are
// left out and the seen ones kept; the cut mesh is consistent; and a
// synthetic scan's files agree with each other and with the complete room.
#include <gtest/gtest.h>

#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "engine/render/mesh_renderer.h"
#include "host/scan/scannet_annotations.h"
#include "host/simulation/camera.h"
#include "host/synth/labelled_mesh.h"
#include "host/synth/observed_surface.h"
#include "host/synth/synthetic_scan.h"
#include "tests/reference/ray_caster.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;
using Eigen::Vector3f;
using host::synth::LabelledMesh;
using host::synth::PartInfo;

PartInfo part(uint16_t label, uint16_t instance) {
  PartInfo p;
  p.label = label;
  p.instance = instance;
  return p;
}

engine::LabelledMeshView view_of(const LabelledMesh& m) {
  engine::LabelledMeshView v;
  v.positions = m.mesh.positions;
  v.colors = m.mesh.colors;
  v.labels = m.labels;
  v.instances = m.instances;
  v.indices = m.mesh.indices;
  return v;
}

// A camera at (0, 0, 1.2) looking along +y sees: a wall at y = 3 (x -2 .. 0.5,
// instance 1), a box in front of it (instance 2) hiding a small box behind
// it (instance 3), a patch beyond the fused depth range at y = 4.5 (instance
// 4) and a patch behind the camera (instance 5).
struct HiddenBoxScene {
  LabelledMesh mesh;
  HiddenBoxScene() {
    host::synth::MeshBuilder b(0.1f);
    b.add_grid(part(1, 1), {-2.0f, 3.0f, 0.0f}, {2.5f, 0.0f, 0.0f}, {0.0f, 0.0f, 2.4f});
    b.add_box(part(3, 2), Eigen::Isometry3f::Identity(), {-0.4f, 1.5f, 0.8f}, {0.4f, 1.7f, 1.6f});
    b.add_box(part(39, 3), Eigen::Isometry3f::Identity(), {-0.15f, 2.0f, 1.05f}, {0.15f, 2.2f, 1.35f});
    b.add_grid(part(11, 4), {1.0f, 4.5f, 0.5f}, {1.5f, 0.0f, 0.0f}, {0.0f, 0.0f, 1.0f});
    b.add_grid(part(1, 5), {-1.0f, -1.0f, 0.0f}, {2.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 2.0f});
    mesh = b.take();
  }
  uint16_t instance_of(size_t triangle) const { return mesh.instances[mesh.mesh.indices[3 * triangle]]; }
  Vector3d vertex(uint32_t v) const {
    return {mesh.mesh.positions[3 * v], mesh.mesh.positions[3 * v + 1], mesh.mesh.positions[3 * v + 2]};
  }
};

engine::RenderCamera looking_along_y(uint32_t w, uint32_t h) {
  engine::RenderCamera c;
  c.width = w;
  c.height = h;
  const float f = 0.72f * static_cast<float>(w);
  c.intrinsics = {f, f, 0.5f * (w - 1), 0.5f * (h - 1)};
  c.camera_to_world = simulation::look_at({0.0, 0.0, 1.2}, {0.0, 5.0, 1.2});
  return c;
}

class ObservedSurface : public GpuTest {};

TEST_F(ObservedSurface, KeepsTheSeenTrianglesAndNoHiddenOne) {
  if (!ctx().limits().fragment_primitive_id) GTEST_SKIP() << "no geometryShader feature on this device";
  const HiddenBoxScene scene;
  const uint32_t w = 160, h = 120;
  const engine::RenderCamera camera = looking_along_y(w, h);
  const engine::RenderMesh gpu_mesh(ctx(), view_of(scene.mesh));
  engine::MeshRenderer renderer(ctx(), w, h, true);
  const engine::RenderedView view = renderer.render(gpu_mesh, camera);

  // The sensor: exact depth in millimetres, nothing in columns u < 20 (a
  // dropout band).
  constexpr uint32_t kDropped = 20;
  std::vector<uint16_t> depth_mm(view.pixel_count(), 0);
  for (uint32_t v = 0; v < h; ++v) {
    for (uint32_t u = kDropped; u < w; ++u) {
      const size_t p = size_t(v) * w + u;
      depth_mm[p] = static_cast<uint16_t>(std::lround(view.depth[p] * 1000.0f));
    }
  }
  const size_t triangles = scene.mesh.mesh.triangle_count();
  host::synth::SurfaceObservations observations(triangles, 0.1f, 4.0f);
  observations.add_frame(view.triangle, depth_mm);
  EXPECT_EQ(observations.frames(), 1u);
  const std::vector<uint8_t> seen = observations.observed();

  // Where each vertex lands in the image.
  const Eigen::Matrix4d w2c = camera.world_to_camera();
  const auto pixel_of = [&](uint32_t v) {
    const Vector3d c = (w2c * scene.vertex(v).homogeneous()).head<3>();
    return Eigen::Vector2d(camera.intrinsics.fx * c.x() / c.z() + camera.intrinsics.cx,
                           camera.intrinsics.fy * c.y() / c.z() + camera.intrinsics.cy);
  };
  const reference::RayCaster caster(view_of(scene.mesh));
  const Vector3d eye = camera.camera_to_world.topRightCorner<3, 1>();
  size_t wall_seen = 0, wall_checked = 0, front_seen = 0;
  for (size_t t = 0; t < triangles; ++t) {
    const uint16_t instance = scene.instance_of(t);
    const uint32_t* tri = &scene.mesh.mesh.indices[3 * t];
    if (instance == 3 || instance == 4 || instance == 5) {
      EXPECT_FALSE(seen[t]) << "triangle " << t << " of instance " << instance << " is hidden, too far or behind";
      continue;
    }
    const Vector3d centre = (scene.vertex(tri[0]) + scene.vertex(tri[1]) + scene.vertex(tri[2])) / 3.0;
    if (instance == 2) {
      // The occluder: its face towards the camera (y = 1.5) is seen, the one
      // towards the wall is not.
      if (std::abs(centre.y() - 1.7) < 1e-4) {
        EXPECT_FALSE(seen[t]) << "back face triangle " << t;
      }
      if (std::abs(centre.y() - 1.5) < 1e-4) {
        EXPECT_TRUE(seen[t]) << "front face triangle " << t;
        front_seen += seen[t];
      }
      continue;
    }
    // The wall: all in the dropout band means unseen; clear of it and not
    // behind the box (the ray caster's ray to its centre hits it) means seen.
    const Eigen::Vector2d a = pixel_of(tri[0]), b = pixel_of(tri[1]), c = pixel_of(tri[2]);
    const double max_u = std::max({a.x(), b.x(), c.x()}), min_u = std::min({a.x(), b.x(), c.x()});
    if (max_u < kDropped - 1.0) {
      EXPECT_FALSE(seen[t]) << "wall triangle " << t << " lies in the dropout band";
    }
    const Eigen::Vector2d pc = pixel_of(tri[0]) / 3 + pixel_of(tri[1]) / 3 + pixel_of(tri[2]) / 3;
    const bool in_image = min_u > kDropped + 2.0 && max_u < w - 3.0 && pc.y() > 2.0 && pc.y() < h - 3.0;
    const auto hit = caster.cast(eye, centre - eye, 0.0, 2.0);
    if (in_image && hit && hit->triangle == t) {
      ++wall_checked;
      wall_seen += seen[t];
      EXPECT_TRUE(seen[t]) << "wall triangle " << t << " is in plain view";
    }
  }
  EXPECT_GT(wall_checked, 300u);  // the checks must not pass for want of triangles
  EXPECT_GT(front_seen, 50u);

  // The cut keeps exactly the seen triangles, and nothing of the hidden box.
  const LabelledMesh cut = host::synth::keep_triangles(scene.mesh, seen);
  EXPECT_EQ(cut.mesh.triangle_count(), static_cast<size_t>(std::count(seen.begin(), seen.end(), 1)));
  for (uint16_t instance : cut.instances) EXPECT_TRUE(instance == 1 || instance == 2) << instance;
}

TEST(SurfaceObservationsCounts, OnlyPixelsWithDepthInTheFusedRange) {
  host::synth::SurfaceObservations o(3, 0.1f, 4.0f);
  const std::vector<uint32_t> ids = {0, 1, 1, 2, 2, 3, 3, 3};
  const std::vector<uint16_t> depth = {500, 0, 99, 100, 4000, 4001, 2000, 2000};
  o.add_frame(ids, depth);
  o.add_frame(ids, depth);
  // Triangle 0: a hole and 99 mm, never; triangle 1: 100 and 4000 mm, both
  // ends inclusive; triangle 2: 2000 mm twice, 4001 mm not.
  EXPECT_EQ(o.pixels_per_triangle(), (std::vector<uint32_t>{0, 4, 4}));
  EXPECT_EQ(o.observed(), (std::vector<uint8_t>{0, 1, 1}));
  EXPECT_EQ(o.observed(5), (std::vector<uint8_t>{0, 0, 0}));
  EXPECT_THROW(o.add_frame(ids, std::vector<uint16_t>(7, 1000)), std::invalid_argument);
  EXPECT_THROW(o.add_frame(std::vector<uint32_t>{4}, std::vector<uint16_t>{1000}), std::invalid_argument);
}

TEST(KeepTriangles, RenumbersVerticesAndCarriesEveryArray) {
  host::synth::MeshBuilder b(2.0f);
  b.add_grid(part(1, 1), {0, 0, 0}, {1, 0, 0}, {0, 1, 0});   // vertices 0-3, triangles 0-1, segment 0
  b.add_grid(part(5, 2), {2, 0, 0}, {1, 0, 0}, {0, 2, 0});   // vertices 4-7, triangles 2-3, segment 1
  const LabelledMesh m = b.take();
  ASSERT_EQ(m.mesh.triangle_count(), 4u);
  EXPECT_NEAR(host::synth::triangle_area(m.mesh), 3.0, 1e-9);
  const std::vector<uint8_t> keep = {0, 0, 1, 0};
  EXPECT_NEAR(host::synth::triangle_area(m.mesh, keep), 1.0, 1e-9);

  const LabelledMesh cut = host::synth::keep_triangles(m, keep);
  ASSERT_EQ(cut.mesh.triangle_count(), 1u);
  ASSERT_EQ(cut.mesh.vertex_count(), 3u);
  EXPECT_EQ(cut.labels.size(), 3u);
  EXPECT_EQ(cut.instances.size(), 3u);
  EXPECT_EQ(cut.segments.size(), 3u);
  EXPECT_EQ(cut.mesh.normals.size(), 9u);
  EXPECT_EQ(cut.mesh.colors.size(), 9u);
  for (int k = 0; k < 3; ++k) {
    const uint32_t before = m.mesh.indices[6 + k], after = cut.mesh.indices[k];
    ASSERT_LT(after, 3u);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(cut.mesh.positions[3 * after + c], m.mesh.positions[3 * before + c]);
    EXPECT_EQ(cut.labels[after], 5);
    EXPECT_EQ(cut.instances[after], 2);
    EXPECT_EQ(cut.segments[after], 1u);
  }
  EXPECT_THROW(host::synth::keep_triangles(m, std::vector<uint8_t>(3, 1)), std::invalid_argument);
}

// ------------------------------------------------------------ a synthetic scan

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("semfuse-test-synth-gt-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

using PositionLabel = std::tuple<float, float, float, uint16_t>;

std::multiset<PositionLabel> position_labels(const host::ScanNetLabeledMesh& m) {
  std::multiset<PositionLabel> out;
  for (size_t v = 0; v < m.mesh.vertex_count(); ++v) {
    out.insert({m.mesh.positions[3 * v], m.mesh.positions[3 * v + 1], m.mesh.positions[3 * v + 2], m.labels[v]});
  }
  return out;
}

class SynthGroundTruth : public GpuTest {};

TEST_F(SynthGroundTruth, FilesAgreeAndHoldPartOfTheCompleteRoom) {
  const fs::path out = fresh_dir("files");
  host::synth::SynthOptions o;
  o.out_dir = out;
  o.frames = 12;
  o.width = 160;
  o.height = 120;
  o.seed = 21;
  const host::synth::SynthSummary summary = host::synth::write_synthetic_scan(ctx(), o);
  const fs::path scene = summary.scene_dir;
  const std::string name = o.name;

  // The loader checks labels.ply against the mesh, segs.json's length, and
  // every group's segments and label; here, what it does not.
  const host::ScanNetGroundTruth gt = host::load_scannet_ground_truth(scene, name);
  const host::ScanNetGroundTruthFiles files = host::scannet_ground_truth_paths(scene, name);
  const host::ScanNetSegmentation segs = host::read_scannet_segs_json(files.segs);
  const host::ScanNetAggregation aggregation = host::read_scannet_aggregation_json(files.aggregation);
  ASSERT_EQ(segs.seg_indices.size(), gt.mesh.vertex_count());
  EXPECT_EQ(gt.mesh.vertex_count(), summary.vertices);
  EXPECT_EQ(gt.mesh.triangle_count(), summary.triangles);
  std::set<uint32_t> grouped;
  std::set<uint16_t> group_instances;
  for (const host::ScanNetSegGroup& g : aggregation.seg_groups) {
    EXPECT_FALSE(g.segments.empty()) << "object " << g.object_id << " has no segment";
    grouped.insert(g.segments.begin(), g.segments.end());
    group_instances.insert(static_cast<uint16_t>(g.object_id + 1));
  }
  // Every segment left has its object, every object left has a vertex.
  EXPECT_EQ(grouped, std::set<uint32_t>(segs.seg_indices.begin(), segs.seg_indices.end()));
  EXPECT_EQ(group_instances, std::set<uint16_t>(gt.instances.begin(), gt.instances.end()));
  EXPECT_EQ(aggregation.seg_groups.size(), summary.objects_observed);
  EXPECT_LT(summary.objects_observed, summary.objects);  // 12 frames see part of the room
  EXPECT_GT(summary.objects_observed, 0u);

  // The complete room: more than the ground truth, and every ground-truth
  // vertex one of its vertices with the same label.
  const host::ScanNetLabeledMesh complete = host::read_scannet_labels_ply(scene / (name + "_complete.labels.ply"));
  const host::ScanNetMesh complete_plain = host::read_scannet_mesh_ply(scene / (name + "_complete.ply"));
  EXPECT_EQ(complete_plain.positions, complete.mesh.positions);
  EXPECT_EQ(complete.mesh.vertex_count(), summary.complete_vertices);
  EXPECT_LT(gt.mesh.vertex_count(), complete.mesh.vertex_count());
  const host::ScanNetLabeledMesh labelled = host::read_scannet_labels_ply(files.labels_mesh);
  const std::multiset<PositionLabel> all = position_labels(complete), kept = position_labels(labelled);
  EXPECT_TRUE(std::includes(all.begin(), all.end(), kept.begin(), kept.end()));

  // The record says how much was observed, and agrees with the summary.
  std::ifstream in(scene / (name + "_synth.json"));
  const nlohmann::json record = nlohmann::json::parse(in);
  EXPECT_EQ(record["frames"], 12);
  EXPECT_EQ(record["observed"]["vertices"], summary.vertices);
  EXPECT_EQ(record["complete"]["vertices"], summary.complete_vertices);
  const double share = record["observed"]["area_share"];
  EXPECT_GT(share, 0.01);
  EXPECT_LT(share, 1.0);
  EXPECT_NEAR(share, record["observed"]["area_m2"].get<double>() / record["complete"]["area_m2"].get<double>(), 1e-12);
  EXPECT_DOUBLE_EQ(share, summary.observed_area_share());
  fs::remove_all(out);
}

}  // namespace
}  // namespace semfuse::test
