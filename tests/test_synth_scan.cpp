// `semfuse synth` end to end: a tiny scan is complete, ScanNet-shaped and
// byte-for-byte reproducible, an interrupted one leaves nothing, and fusing
// it gives a mesh within a voxel of its ground truth. Reconstructing scans
// in turn in one process gives each the mesh a fresh process would.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "engine/vk/context.h"
#include "host/crf/crf_setup.h"
#include "host/pipeline/reconstruction.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_annotations.h"
#include "host/scan/sens_file.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/synth/synthetic_scan.h"
#include "host/simulation/mesh_distance.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("semfuse-test-synth-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

host::synth::SynthOptions tiny(const fs::path& out, uint64_t seed, int frames = 20) {
  host::synth::SynthOptions o;
  o.out_dir = out;
  o.name = "scene0000_00";
  o.frames = frames;
  o.width = 160;
  o.height = 120;
  o.seed = seed;
  return o;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every file under dir, relative path -> bytes.
std::map<std::string, std::string> contents(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = slurp(e.path());
  }
  return files;
}

class SynthScan : public GpuTest {};

TEST_F(SynthScan, WritesAScanNetShapedScan) {
  const fs::path out = fresh_dir("layout");
  const auto summary = host::synth::write_synthetic_scan(ctx(), tiny(out, 11));
  const fs::path scene = out / "scene0000_00";
  EXPECT_EQ(summary.scene_dir, scene);
  EXPECT_FALSE(fs::exists(out / "scene0000_00.partial"));

  const host::SensReader sens(scene / "scene0000_00.sens");
  EXPECT_EQ(sens.frame_count(), 20u);
  EXPECT_EQ(sens.header().depth_width, 160u);
  EXPECT_EQ(sens.header().color_compression, host::SensColorCompression::jpeg);
  EXPECT_EQ(sens.header().depth_compression, host::SensDepthCompression::zlib);
  // Depth has holes and measurements: a sensor, not a perfect rendering.
  const std::vector<uint16_t> depth = sens.read_frame(5).depth;
  size_t holes = 0;
  for (uint16_t d : depth) holes += d == 0;
  EXPECT_GT(holes, 0u);
  EXPECT_LT(holes, depth.size() / 4);

  // The ground truth is what the 20 frames saw; the complete room beside it
  // holds every benchmark class.
  const host::ScanNetGroundTruth gt = host::load_scannet_ground_truth(scene, "scene0000_00");
  ASSERT_EQ(gt.nyu40_labels.size(), gt.mesh.vertex_count());
  ASSERT_EQ(gt.instances.size(), gt.mesh.vertex_count());
  EXPECT_EQ(std::set<uint16_t>(gt.instances.begin(), gt.instances.end()).size(), summary.objects_observed);
  const host::ScanNetLabeledMesh complete = host::read_scannet_labels_ply(scene / "scene0000_00_complete.labels.ply");
  std::set<uint16_t> classes(complete.labels.begin(), complete.labels.end());
  for (uint16_t c : {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39}) {
    EXPECT_TRUE(classes.count(c)) << "class " << c;
  }
  EXPECT_GT(complete.mesh.vertex_count(), gt.mesh.vertex_count());

  // 2D ground truth for every frame, ScanNet label ids and instance ids.
  for (int i : {0, 19}) {
    const cv::Mat labels = cv::imread((scene / "label-filt" / (std::to_string(i) + ".png")).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat inst = cv::imread((scene / "instance-filt" / (std::to_string(i) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(labels.type(), CV_16UC1);
    ASSERT_EQ(inst.type(), CV_8UC1);
    EXPECT_EQ(labels.cols, 160);
    double lo, hi;
    cv::minMaxLoc(inst, &lo, &hi);
    EXPECT_GT(hi, 0.0);
  }
  // The reader opens it as a scan.
  const auto scan = host::open_scan(scene);
  EXPECT_EQ(scan->info().frame_count, 20u);
}

TEST_F(SynthScan, SameSeedSameBytes) {
  const fs::path a = fresh_dir("same-a"), b = fresh_dir("same-b"), c = fresh_dir("same-c");
  host::synth::write_synthetic_scan(ctx(), tiny(a, 5, 6));
  host::synth::write_synthetic_scan(ctx(), tiny(b, 5, 6));
  host::synth::write_synthetic_scan(ctx(), tiny(c, 6, 6));
  const auto fa = contents(a), fb = contents(b), fc = contents(c);
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) EXPECT_TRUE(fb.at(name) == bytes) << name << " differs between runs";
  EXPECT_FALSE(fa.at("scene0000_00/scene0000_00.sens") == fc.at("scene0000_00/scene0000_00.sens"));
}

// --frame-step K writes every K-th frame of the K-times longer walk.
TEST_F(SynthScan, FrameStepKeepsEveryKthFrameOfTheLongerWalk) {
  const fs::path all_dir = fresh_dir("step-all"), step_dir = fresh_dir("step-4");
  auto every = tiny(all_dir, 9, 12);
  every.sensor_noise = false;  // the noise is drawn per written frame
  host::synth::write_synthetic_scan(ctx(), every);
  auto stepped = tiny(step_dir, 9, 3);
  stepped.sensor_noise = false;
  stepped.frame_step = 4;
  host::synth::write_synthetic_scan(ctx(), stepped);
  const host::SensReader all(all_dir / "scene0000_00" / "scene0000_00.sens");
  const host::SensReader step(step_dir / "scene0000_00" / "scene0000_00.sens");
  ASSERT_EQ(step.frame_count(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(step.frame(i).camera_to_world, all.frame(4 * i).camera_to_world) << "frame " << i;
    EXPECT_EQ(step.read_frame(i).depth, all.read_frame(4 * i).depth) << "frame " << i;
  }
  EXPECT_NE(step.frame(1).camera_to_world, all.frame(1).camera_to_world);
  auto bad = tiny(fresh_dir("step-bad"), 9, 3);
  bad.frame_step = 0;
  EXPECT_THROW(host::synth::write_synthetic_scan(ctx(), bad), std::invalid_argument);
}

TEST_F(SynthScan, InterruptedOrRefusedLeavesNothingBehind) {
  const fs::path out = fresh_dir("interrupt");
  auto options = tiny(out, 2, 10);
  int calls = 0;
  options.interrupted = [&]() { return ++calls > 3; };
  EXPECT_THROW(host::synth::write_synthetic_scan(ctx(), options), std::runtime_error);
  EXPECT_TRUE(fs::is_empty(out)) << "an interrupted scan left files";

  // An existing scene is not replaced without overwrite.
  auto ok = tiny(out, 2, 2);
  host::synth::write_synthetic_scan(ctx(), ok);
  try {
    host::synth::write_synthetic_scan(ctx(), ok);
    ADD_FAILURE() << "overwrote an existing scan";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("already exists"), std::string::npos) << e.what();
  }
}

TEST_F(SynthScan, FusedMeshIsWithinAVoxelOfTheGroundTruth) {
  const fs::path out = fresh_dir("fuse");
  auto options = tiny(out, 3, 60);
  options.width = 320;
  options.height = 240;
  host::synth::write_synthetic_scan(ctx(), options);
  const fs::path scene = out / "scene0000_00";

  host::ReconstructOptions ro;
  ro.tsdf.voxel_size = 0.03f;
  host::Reconstruction reconstruction(ctx(), ro);
  const auto scan = host::open_scan(scene);
  std::atomic<bool> stop{false};
  const host::ReconstructResult result = reconstruction.run(*scan, nullptr, stop);
  ASSERT_GT(result.mesh.vertex_count(), 1000u);

  const host::ScanNetGroundTruth gt = host::load_scannet_ground_truth(scene, "scene0000_00");
  const simulation::TriangleMeshDistance truth(gt.mesh.positions, gt.mesh.indices, 0.1);
  double sum = 0.0;
  const size_t n = result.mesh.vertex_count();
  for (size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d p(result.mesh.positions[3 * v], result.mesh.positions[3 * v + 1], result.mesh.positions[3 * v + 2]);
    sum += truth.distance(p, 0.3);
  }
  const double mean_voxels = sum / n / ro.tsdf.voxel_size;
  RecordProperty("mean_distance_voxels", std::to_string(mean_voxels));
  std::printf("fused %zu vertices: mean distance to the ground-truth mesh %.3f voxels\n", n, mean_voxels);
  EXPECT_LT(mean_voxels, 1.0);
}

// The brief's batch use: one process reconstructs many scans in turn, and
// every scan's state lives in its Reconstruction, so a scan's labelled,
// CRF-refined mesh is the same to the bit whether it comes first, after
// another scan, or from a context of its own.
engine::TriangleMesh labelled_reconstruction(engine::vk::Context& context, const fs::path& scene) {
  const auto scan = host::open_scan(scene);
  const auto label_map = host::find_scannet_label_map(scene);
  auto semantics = std::make_shared<host::SemanticOptions>();
  semantics->segmenter = host::make_segmenter("simulated:1", scan->info(), semantics->classes, &*label_map);
  host::ReconstructOptions options;
  options.tsdf.voxel_size = 0.04f;
  options.crf = host::crf_params_from_options(semantics->classes, "", "", false);
  options.semantics = semantics;
  host::Reconstruction reconstruction(context, options);
  std::atomic<bool> stop{false};
  host::ReconstructResult result = reconstruction.run(*scan, nullptr, stop);
  EXPECT_TRUE(result.crf_stats.has_value());
  return std::move(result.mesh);
}

void expect_same_mesh(const engine::TriangleMesh& a, const engine::TriangleMesh& b, const char* what) {
  EXPECT_EQ(a.positions, b.positions) << what;
  EXPECT_EQ(a.normals, b.normals) << what;
  EXPECT_EQ(a.colors, b.colors) << what;
  EXPECT_EQ(a.indices, b.indices) << what;
  EXPECT_EQ(a.class_confidences, b.class_confidences) << what;
}

TEST_F(SynthScan, ScansInTurnGiveTheMeshesOfFreshRuns) {
  const fs::path first_out = fresh_dir("turn-a"), second_out = fresh_dir("turn-b");
  host::synth::write_synthetic_scan(ctx(), tiny(first_out, 5, 8));
  host::synth::write_synthetic_scan(ctx(), tiny(second_out, 6, 8));
  const fs::path first = first_out / "scene0000_00", second = second_out / "scene0000_00";

  const engine::TriangleMesh a = labelled_reconstruction(ctx(), first);
  const engine::TriangleMesh b = labelled_reconstruction(ctx(), second);
  const engine::TriangleMesh a_again = labelled_reconstruction(ctx(), first);
  ASSERT_GT(a.vertex_count(), 500u);
  ASSERT_EQ(a.class_confidences.size(), a.vertex_count() * 20);
  EXPECT_NE(a.positions, b.positions) << "the two scans should differ";
  expect_same_mesh(a_again, a, "the first scan again, after the second");

  engine::vk::Context own_context;
  expect_same_mesh(labelled_reconstruction(own_context, second), b, "the second scan in a context of its own");
  fs::remove_all(first_out);
  fs::remove_all(second_out);
}

}  // namespace
}  // namespace semfuse::test
