// The host side end to end: the frame-folder reader on real RGB-D frames
// (../shared/data/tsdf-fusion-sample, skipped when absent) and on folders we
// break on purpose, a whole Reconstruction run into a PLY that reads back, and
// the reconstruct command's outputs (mesh.ply, mesh.glb, report.json).
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "host/cli/commands.h"
#include "host/io/gltf_reader.h"
#include "host/io/ply_mesh_reader.h"
#include "host/io/ply_writer.h"
#include "host/pipeline/reconstruction.h"
#include "host/scan/scan_source.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/handheld_trajectory.h"
#include "host/simulation/rgbd_renderer.h"
#include "host/simulation/rgbd_scan_writer.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("semfuse-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A small synthetic scan in the frame-folder layout.
fs::path write_small_scan(const std::string& name, int frames) {
  const fs::path dir = fresh_dir(name);
  const auto scene = simulation::AnalyticScene::box_room();
  const auto camera = simulation::PinholeCamera::with_fov(160, 120, 60.0);
  const auto poses = simulation::handheld_trajectory(scene, frames, 3);
  std::vector<simulation::RgbdFrame> rendered;
  for (int i = 0; i < frames; ++i) {
    rendered.push_back(simulation::render_rgbd(scene, camera, poses[i], {}, simulation::frame_seed(3, i)));
  }
  simulation::write_frame_folder(dir, camera, rendered);
  return dir;
}

class ScanReconstruct : public GpuTest {};

TEST_F(ScanReconstruct, ReadsTheRealSample) {
  const auto data = shared_data_dir();
  if (!data || !fs::exists(*data / "tsdf-fusion-sample")) GTEST_SKIP() << "../shared/data not present";
  const auto scan = host::open_scan(*data / "tsdf-fusion-sample");
  EXPECT_EQ(scan->info().layout, "frame folder");
  EXPECT_EQ(scan->info().frame_count, 50u);
  EXPECT_EQ(scan->info().depth_width, 640u);
  EXPECT_EQ(scan->info().depth_height, 480u);
  EXPECT_NEAR(scan->info().depth_intrinsics.fx, 615.195f, 1e-3);
  const host::Frame f = scan->read_frame(0);
  EXPECT_EQ(f.index, 15u);  // the sample's frames are numbered 15, 17, ...
  EXPECT_EQ(f.rgba.size(), 640u * 480u);
  EXPECT_TRUE(f.pose_valid);
  EXPECT_TRUE(f.camera_to_world.isApprox(Eigen::Matrix4d::Identity(), 1e-6));
}

TEST_F(ScanReconstruct, ReconstructsTheRealSample) {
  const auto data = shared_data_dir();
  if (!data || !fs::exists(*data / "tsdf-fusion-sample")) GTEST_SKIP() << "../shared/data not present";
  const auto scan = host::open_scan(*data / "tsdf-fusion-sample");
  host::ReconstructOptions options;
  options.frames = host::FrameSelection::parse("0:50:5");
  host::Reconstruction r(ctx(), options);
  std::atomic<bool> stop{false};
  const host::ReconstructResult result = r.run(*scan, nullptr, stop);
  EXPECT_EQ(result.frames_integrated, 10u);
  EXPECT_GT(result.mesh.triangle_count(), 2000u);
}

TEST_F(ScanReconstruct, SyntheticScanToPlyAndBack) {
  const fs::path dir = write_small_scan("synthetic", 6);
  const auto scan = host::open_scan(dir);
  host::Reconstruction r(ctx(), {});
  std::atomic<bool> stop{false};
  const host::ReconstructResult result = r.run(*scan, nullptr, stop);
  ASSERT_EQ(result.frames_integrated, 6u);
  ASSERT_GT(result.mesh.triangle_count(), 1000u);
  host::write_ply(dir / "mesh.ply", result.mesh);
  EXPECT_FALSE(fs::exists(dir / "mesh.ply.partial"));
  const engine::TriangleMesh back = host::read_ply(dir / "mesh.ply");
  EXPECT_EQ(back.positions, result.mesh.positions);
  EXPECT_EQ(back.normals, result.mesh.normals);
  EXPECT_EQ(back.colors, result.mesh.colors);
  EXPECT_EQ(back.indices, result.mesh.indices);
  fs::remove_all(dir);
}

TEST_F(ScanReconstruct, CommandWritesPlyGlbAndReport) {
  const fs::path dir = write_small_scan("command", 4);
  const fs::path out = dir / "out";
  const std::string scan_arg = dir.string(), out_arg = out.string();
  const char* argv[] = {"semfuse", "reconstruct", scan_arg.c_str(), "-o", out_arg.c_str(), "--quiet", "--voxel-size", "0.04"};
  ASSERT_EQ(host::run_semfuse(8, const_cast<char**>(argv)), 0);
  for (const char* name : {"mesh.ply", "mesh.glb", "report.json"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
    EXPECT_FALSE(fs::exists(out / (std::string(name) + ".partial"))) << name;
  }
  nlohmann::json report;
  std::ifstream(out / "report.json") >> report;
  const engine::TriangleMesh ply = host::read_ply(out / "mesh.ply");
  const host::GlbContents glb = host::read_glb(out / "mesh.glb");
  ASSERT_GT(ply.vertex_count(), 100u);
  EXPECT_EQ(glb.mesh.vertex_count(), report["mesh"]["vertices"].get<size_t>());
  EXPECT_EQ(glb.mesh.vertex_count(), ply.vertex_count());
  EXPECT_EQ(glb.mesh.triangle_count(), ply.triangle_count());
  // Both files carry the same mesh; the glTF one also the run's parameters.
  EXPECT_EQ(glb.mesh.positions, ply.positions);
  EXPECT_EQ(glb.mesh.colors, ply.colors);
  EXPECT_EQ(glb.mesh.indices, ply.indices);
  EXPECT_EQ(glb.extras["parameters"], report["parameters"]);
  EXPECT_EQ(glb.extras["parameters"]["voxel_size"].get<float>(), 0.04f);
  fs::remove_all(dir);
}

TEST_F(ScanReconstruct, InvalidPosesAreSkippedAndCounted) {
  const fs::path dir = write_small_scan("badpose", 4);
  {
    std::ofstream pose(dir / "frame-000002.pose.txt");
    pose << "-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n";
  }
  const auto scan = host::open_scan(dir);
  host::Reconstruction r(ctx(), {});
  std::atomic<bool> stop{false};
  const host::ReconstructResult result = r.run(*scan, nullptr, stop);
  EXPECT_EQ(result.frames_total, 4u);
  EXPECT_EQ(result.frames_integrated, 3u);
  EXPECT_EQ(result.frames_skipped, 1u);
  fs::remove_all(dir);
}

// Poses that are not rigid (issue 21: fused as if rigid) are skipped and
// counted like lost tracking: in report.json and in the summary line.
TEST_F(ScanReconstruct, NonRigidPosesAreSkippedAndCounted) {
  const fs::path dir = write_small_scan("nonrigid", 5);
  const std::vector<std::pair<std::string, std::string>> poses = {
      {"frame-000001.pose.txt", "0 0 0 0\n0 0 0 0\n0 0 0 0\n0 0 0 0\n"},             // all zeros
      {"frame-000002.pose.txt", "1.5 0 0 0\n0 1.5 0 0\n0 0 1.5 1\n0 0 0 1\n"},         // scaled
      {"frame-000003.pose.txt", "-1 0 0 0\n0 1 0 0\n0 0 1 1\n0 0 0 1\n"},             // mirrored
      {"frame-000004.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 1\n0 0 0.25 1\n"}};         // projective
  for (const auto& [name, text] : poses) std::ofstream(dir / name, std::ios::trunc) << text;
  const std::string scan_arg = dir.string(), out_arg = (dir / "out").string();
  const char* argv[] = {"semfuse", "reconstruct", scan_arg.c_str(), "-o", out_arg.c_str(), "--voxel-size", "0.04"};
  testing::internal::CaptureStderr();
  const int rc = host::run_semfuse(7, const_cast<char**>(argv));
  const std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("semfuse: 1 frames fused (4 skipped)"), std::string::npos) << err;
  nlohmann::json report;
  std::ifstream(dir / "out" / "report.json") >> report;
  EXPECT_EQ(report["frames"]["total"], 5);
  EXPECT_EQ(report["frames"]["integrated"], 1);
  EXPECT_EQ(report["frames"]["skipped"], 4);
  EXPECT_EQ(host::open_scan(dir)->info().invalid_pose_count, 4u);
  fs::remove_all(dir);
}

// An empty mesh from a scan with frames is surely a mistake: a warning on
// stderr that says why it may be, recorded in report.json (issue 21: depth
// shifts of 1e-30 and 1e30 gave "0 vertices", exit 0, and nothing else).
TEST_F(ScanReconstruct, EmptyMeshSaysWhy) {
  const fs::path dir = write_small_scan("empty-mesh", 3);
  auto run = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"semfuse", "reconstruct", dir.string(), "-o", (dir / "out").string(), "--quiet"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    testing::internal::CaptureStderr();
    const int rc = host::run_semfuse(static_cast<int>(argv.size()), argv.data());
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(rc, 0) << err;
    nlohmann::json report;
    std::ifstream(dir / "out" / "report.json") >> report;
    EXPECT_EQ(report["mesh"]["vertices"], 0);
    EXPECT_EQ(report["warnings"].size(), 1u) << report["warnings"];
    const std::string warning = report["warnings"].empty() ? "" : report["warnings"][0].get<std::string>();
    EXPECT_NE(err.find("semfuse: warning: " + warning + "\n"), std::string::npos) << err;
    return warning;
  };
  // Depth (about 1 to 4 m in the box room) outside the range asked for.
  EXPECT_EQ(run({"--depth-min", "5", "--depth-max", "6"}).find(
                "0 vertices: no depth of the 3 fused frames lies within the depth range (--depth-min .. --depth-max: "
                "5 .. 6 m); it spans "),
            0u);
  // No usable pose.
  for (int i = 0; i < 3; ++i) {
    std::ofstream(dir / ("frame-00000" + std::to_string(i) + ".pose.txt"), std::ios::trunc)
        << "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n";
  }
  EXPECT_EQ(run({}), "0 vertices: all 3 selected frames were skipped for invalid poses (inf or NaN, or not rigid)");
  // No depth at all.
  const auto poses = simulation::handheld_trajectory(simulation::AnalyticScene::box_room(), 3, 3);
  const cv::Mat zero(120, 160, CV_16UC1, cv::Scalar(0));
  for (int i = 0; i < 3; ++i) {
    std::ofstream pose(dir / ("frame-00000" + std::to_string(i) + ".pose.txt"), std::ios::trunc);
    pose.precision(17);
    for (int r = 0; r < 4; ++r) pose << poses[i](r, 0) << " " << poses[i](r, 1) << " " << poses[i](r, 2) << " " << poses[i](r, 3) << "\n";
    pose.close();
    ASSERT_TRUE(cv::imwrite((dir / ("frame-00000" + std::to_string(i) + ".depth.png")).string(), zero));
  }
  EXPECT_EQ(run({}), "0 vertices: the 3 fused frames hold no depth (every pixel 0)");
  fs::remove_all(dir);
}

// Bad input: one clear error that names the file.
void expect_scan_error(const fs::path& dir, const std::string& file_part, const std::string& what_part) {
  try {
    const auto scan = host::open_scan(dir);
    for (size_t i = 0; i < scan->info().frame_count; ++i) scan->read_frame(i);
    FAIL() << "expected a ScanError";
  } catch (const host::ScanError& e) {
    EXPECT_NE(std::string(e.what()).find(file_part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what_part), std::string::npos) << e.what();
  }
}

TEST(ScanErrors, MissingFolderNamesIt) { expect_scan_error("/nonexistent/scan", "/nonexistent/scan", "no such"); }

TEST(ScanErrors, BrokenFilesAreNamed) {
  const fs::path dir = write_small_scan("broken", 3);
  fs::remove(dir / "intrinsics.K.txt");
  expect_scan_error(dir, dir.string(), "intrinsics");
  simulation::write_intrinsics(dir, simulation::PinholeCamera::with_fov(160, 120, 60.0));
  {
    std::ofstream png(dir / "frame-000001.depth.png", std::ios::trunc);
    png << "not a png";
  }
  expect_scan_error(dir, "frame-000001.depth.png", "PNG");
  fs::remove_all(dir);
  const fs::path dir2 = write_small_scan("broken2", 2);
  {
    std::ofstream pose(dir2 / "frame-000001.pose.txt", std::ios::trunc);
    pose << "1 0 0\n";
  }
  expect_scan_error(dir2, "frame-000001.pose.txt", "16 numbers");
  fs::remove(dir2 / "frame-000000.pose.txt");
  expect_scan_error(dir2, "frame-000000.pose.txt", "missing");
  fs::remove_all(dir2);
}

// Intrinsics checked against the depth images where the scan is opened
// (issue 21: cy = -1e6, or a 1x19200 depth image, reached fusion as
// "allocation: 210056 rays crossed more blocks than one walk takes").
TEST(ScanErrors, IntrinsicsMustFitTheDepthImages) {
  const fs::path dir = write_small_scan("intrinsics-fit", 2);
  const fs::path k = dir / "intrinsics.K.txt";
  const auto camera = simulation::PinholeCamera::with_fov(160, 120, 60.0);
  std::ofstream(k, std::ios::trunc) << camera.fx << " 0 " << camera.cx << "\n0 " << camera.fy << " -1e6\n0 0 1\n";
  expect_scan_error(dir, k.string(), "principal point (79.5, -1e+06) lies outside the 160x120 image");
  simulation::write_intrinsics(dir, camera);
  EXPECT_NO_THROW(host::open_scan(dir));
  const cv::Mat tall(19200, 1, CV_16UC1, cv::Scalar(1000));
  ASSERT_TRUE(cv::imwrite((dir / "frame-000000.depth.png").string(), tall));
  expect_scan_error(dir, k.string(), "principal point (79.5, 59.5) lies outside the 1x19200 image");
  std::ofstream(k, std::ios::trunc) << camera.fx << " 0 0\n0 " << camera.fy << " " << camera.cy << "\n0 0 1\n";
  expect_scan_error(dir, k.string(), "the 1x19200 image's corner rays lie 89.");
  fs::remove_all(dir);
}

TEST(FrameSelection, ParsesRanges) {
  EXPECT_EQ(host::FrameSelection::parse("2:10:3").positions(100), (std::vector<size_t>{2, 5, 8}));
  EXPECT_EQ(host::FrameSelection::parse("::40").positions(100), (std::vector<size_t>{0, 40, 80}));
  EXPECT_EQ(host::FrameSelection::parse("98:").positions(100), (std::vector<size_t>{98, 99}));
  EXPECT_EQ(host::FrameSelection::parse("7").positions(100), (std::vector<size_t>{7}));
  EXPECT_THROW(host::FrameSelection::parse("1:2:0"), std::invalid_argument);
  EXPECT_THROW(host::FrameSelection::parse("a:b"), std::invalid_argument);
}

// Issue 21: a STEP near SIZE_MAX wrapped round and walked the scan
// backwards; numbers past SIZE_MAX said only "stoul"; a selection of no
// frames fused nothing and exited 0.
TEST(FrameSelection, NeitherWrapsNorSelectsNothing) {
  EXPECT_EQ(host::FrameSelection::parse("11::18446744073709551615").positions(12), (std::vector<size_t>{11}));
  EXPECT_EQ(host::FrameSelection::parse("0::18446744073709551614").positions(SIZE_MAX),
            (std::vector<size_t>{0, SIZE_MAX - 1}));
  EXPECT_EQ(host::FrameSelection::parse("3:18446744073709551615:4").positions(12), (std::vector<size_t>{3, 7, 11}));
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message([] { host::FrameSelection::parse("99999999999999999999"); }),
            "--frames '99999999999999999999': 99999999999999999999 is out of range (at most 18446744073709551615)");
  EXPECT_EQ(message([] { host::FrameSelection::parse("1::99999999999999999999"); }),
            "--frames '1::99999999999999999999': 99999999999999999999 is out of range (at most 18446744073709551615)");
  for (const char* text : {"5:2", "12:", "12", "18446744073709551615", "12:100:3"}) {
    EXPECT_EQ(message([&] { host::FrameSelection::parse(text).positions(12); }),
              "--frames '" + std::string(text) + "' selects none of the scan's 12 frames (positions 0 .. 11)");
  }
  EXPECT_EQ(message([] { host::FrameSelection().positions(0); }), "the scan has no frames");
}

}  // namespace
}  // namespace semfuse::test
