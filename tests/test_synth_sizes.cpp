// `semfuse synth` with ScanNet's two cameras: depth and colour at sizes of
// their own, each with ScanNet's intrinsics scaled to it, label-filt and
// instance-filt at colour size. Fused, such a scan has the colours of a
// scan of the same seed whose colour comes from the depth camera: the .sens
// header's intrinsics, the reduced JPEG decode and the registration of
// colour to depth (host/scan/color_registration.h) are all exercised.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "host/pipeline/reconstruction.h"
#include "host/scan/scan_source.h"
#include "host/scan/sens_file.h"
#include "host/synth/synthetic_scan.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("semfuse-test-synth-sizes-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

host::synth::SynthOptions small(const fs::path& out, int frames, std::optional<host::ImageSize> color) {
  host::synth::SynthOptions o;
  o.out_dir = out;
  o.frames = frames;
  o.width = 80;
  o.height = 60;
  o.color_size = color;
  o.seed = 4;
  return o;
}

class SynthSizes : public GpuTest {};

TEST_F(SynthSizes, ColourCameraOfItsOwn) {
  const fs::path out = fresh_dir("layout");
  host::synth::write_synthetic_scan(ctx(), small(out, 3, host::ImageSize{162, 121}));
  const fs::path scene = out / "scene0000_00";
  const host::SensReader sens(scene / "scene0000_00.sens");
  const host::SensHeader& h = sens.header();
  EXPECT_EQ(h.depth_width, 80u);
  EXPECT_EQ(h.depth_height, 60u);
  EXPECT_EQ(h.color_width, 162u);
  EXPECT_EQ(h.color_height, 121u);
  // ScanNet's colour camera (fx 1170.19 at 1296 wide, principal point
  // (647.75, 483.75)) scaled by 1/8; its depth camera's by 1/8.
  EXPECT_FLOAT_EQ(h.color_intrinsic(0, 0), 1170.19f / 8);
  EXPECT_FLOAT_EQ(h.color_intrinsic(1, 1), 1170.19f * 121 / 968);
  EXPECT_NEAR(h.color_intrinsic(0, 2), 80.53125, 1e-4);
  EXPECT_NEAR(h.color_intrinsic(1, 2), 60.03125, 1e-4);
  EXPECT_FLOAT_EQ(h.depth_intrinsic(0, 0), 577.87f / 8);
  EXPECT_FLOAT_EQ(h.depth_intrinsic(0, 2), 39.5f);
  for (const char* kind : {"label-filt", "instance-filt"}) {
    const cv::Mat image = cv::imread((scene / kind / "2.png").string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(image.cols, 162) << kind;
    EXPECT_EQ(image.rows, 121) << kind;
  }
  // The depth camera is the one a scan of one camera has: the same depth.
  const fs::path one = fresh_dir("one-camera");
  host::synth::write_synthetic_scan(ctx(), small(one, 3, std::nullopt));
  const host::SensReader same(one / "scene0000_00" / "scene0000_00.sens");
  EXPECT_EQ(same.header().color_width, 80u);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(sens.read_frame(i).depth, same.read_frame(i).depth) << i;
  fs::remove_all(out);
  fs::remove_all(one);
}

engine::TriangleMesh fused(engine::vk::Context& context, const fs::path& scene) {
  host::ReconstructOptions options;
  options.tsdf.voxel_size = 0.04f;
  host::Reconstruction reconstruction(context, options);
  const auto scan = host::open_scan(scene);
  std::atomic<bool> stop{false};
  return reconstruction.run(*scan, nullptr, stop).mesh;
}

// Mean |RGB| difference per channel, in levels, between two meshes of one
// geometry (the same depth: same vertices in the same order).
double mean_color_difference(const engine::TriangleMesh& a, const engine::TriangleMesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  double sum = 0;
  for (size_t i = 0; i < a.colors.size(); ++i) sum += std::abs(double(a.colors[i]) - double(b.colors[i]));
  return sum / double(a.colors.size());
}

TEST_F(SynthSizes, FusedColoursMatchThoseOfASameSizeScan) {
  const fs::path out = fresh_dir("colours");
  auto two = small(out, 30, host::ImageSize{162, 121});
  two.name = "two";
  auto one = small(out, 30, std::nullopt);
  one.name = "one";
  host::synth::write_synthetic_scan(ctx(), two);
  host::synth::write_synthetic_scan(ctx(), one);
  const engine::TriangleMesh a = fused(ctx(), out / "two"), b = fused(ctx(), out / "one");
  ASSERT_GT(a.vertex_count(), 1000u);
  ASSERT_EQ(a.colors.size(), b.colors.size());
  const double difference = mean_color_difference(a, b);
  RecordProperty("mean_rgb_difference", std::to_string(difference));
  std::printf("%zu vertices: mean |RGB| difference %.2f levels\n", a.vertex_count(), difference);
  // 3.1 levels decoding colour at full size, 3.6 reduced; 30 registering
  // the colour image as if it were the depth camera's.
  EXPECT_LT(difference, 6.0);
  fs::remove_all(out);
}

}  // namespace
}  // namespace semfuse::test
