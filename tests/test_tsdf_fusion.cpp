// GPU TSDF fusion against the plain CPU reference (tests/reference), on
// small scenes: the same allocated block set after every frame, and every
// voxel's TSDF, weight and colour equal within 1e-5 (on lavapipe they are
// bit-identical: both sides do the same float operations in the same order).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <vector>

#include "engine/fusion/tsdf_integrator.h"
#include "engine/map/sparse_volume.h"
#include "host/simulation/camera.h"
#include "tests/reference/tsdf_fusion_reference.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

using engine::FusionFrame;
using engine::TsdfParams;

// A floor plane z = 0 and a sphere resting on it, seen by a pinhole camera;
// depth along the optical axis in millimetres, colour from position.
struct TinyScene {
  Eigen::Vector3d sphere_centre{0.3, 0.2, 0.35};
  double sphere_radius = 0.35;

  std::optional<double> hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    std::optional<double> best;
    if (d.z() < -1e-9) best = -o.z() / d.z();
    const Eigen::Vector3d oc = o - sphere_centre;
    const double b = oc.dot(d), c = oc.squaredNorm() - sphere_radius * sphere_radius;
    const double disc = b * b - c;
    if (disc >= 0) {
      const double t = -b - std::sqrt(disc);
      if (t > 0 && (!best || t < *best)) best = t;
    }
    return best;
  }
};

struct RenderedFrame {
  std::vector<uint16_t> depth;
  std::vector<uint8_t> rgb;
  Eigen::Matrix4d pose;
};

RenderedFrame render(const TinyScene& scene, const engine::PinholeIntrinsics& k, uint32_t w, uint32_t h,
                     const Eigen::Matrix4d& pose, double noise_sigma, uint64_t seed) {
  RenderedFrame f;
  f.pose = pose;
  f.depth.assign(size_t(w) * h, 0);
  f.rgb.assign(size_t(w) * h * 3, 0);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  const Eigen::Matrix3d r = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3d o = pose.topRightCorner<3, 1>();
  for (uint32_t v = 0; v < h; ++v) {
    for (uint32_t u = 0; u < w; ++u) {
      const Eigen::Vector3d ray_cam((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d dir = (r * ray_cam).normalized();
      const auto t = scene.hit(o, dir);
      if (!t) continue;
      const Eigen::Vector3d p = o + *t * dir;
      double z = (r.transpose() * (p - o)).z();
      if (noise_sigma > 0) z += noise(rng);
      const double mm = std::round(z * 1000.0);
      if (mm <= 0 || mm > 65535) continue;
      f.depth[v * w + u] = static_cast<uint16_t>(mm);
      uint8_t* c = &f.rgb[3 * (size_t(v) * w + u)];
      c[0] = static_cast<uint8_t>(std::fmod(std::abs(p.x()) * 400, 256));
      c[1] = static_cast<uint8_t>(std::fmod(std::abs(p.y()) * 400, 256));
      c[2] = static_cast<uint8_t>(std::fmod(std::abs(p.z()) * 400, 256));
    }
  }
  return f;
}

class TsdfFusion : public GpuTest {
 protected:
  // Fuses frames on both sides and compares after every frame; returns the
  // GPU side's totals so tests can check they exercised what they claim.
  engine::FrameIntegrationStats fuse_and_compare(const TsdfParams& params, int frames, double noise_sigma,
                        engine::SparseVolumeParams volume_params, bool with_color = true) {
    volume_params.voxel_size = params.voxel_size;
    const uint32_t w = 160, h = 120;
    const engine::PinholeIntrinsics k{150.0f, 150.0f, 79.5f, 59.5f};
    TinyScene scene;
    engine::SparseVolume volume(ctx(), volume_params);
    engine::TsdfIntegrator gpu_fusion(ctx(), volume, params);
    reference::TsdfFusionReference cpu_fusion(params);
    last_access_ = volume.voxel_access();
    engine::FrameIntegrationStats totals;

    for (int i = 0; i < frames; ++i) {
      const double angle = 0.5 * i;
      const Eigen::Vector3d eye(1.6 * std::cos(angle), 1.6 * std::sin(angle), 1.1 + 0.1 * std::sin(3.0 * i));
      const RenderedFrame r = render(scene, k, w, h, simulation::look_at(eye, {0.2, 0.1, 0.2}), noise_sigma, 100 + i);
      FusionFrame f;
      f.width = w;
      f.height = h;
      f.depth = r.depth.data();
      const std::vector<uint32_t> rgba = engine::pack_rgba(r.rgb.data(), r.rgb.size() / 3);
      f.rgba = with_color ? rgba.data() : nullptr;
      f.intrinsics = k;
      f.camera_to_world = r.pose;
      const auto stats = gpu_fusion.integrate(f);
      totals.rehashes += stats.rehashes;
      totals.freed_blocks += stats.freed_blocks;
      totals.new_blocks += stats.new_blocks;
      cpu_fusion.integrate(f);
      EXPECT_EQ(stats.touched_blocks, cpu_fusion.last_touched().size()) << "frame " << i;
      compare(volume, cpu_fusion.volume(), i);
      if (HasFailure()) break;
    }
    EXPECT_GT(totals.new_blocks, 0u);
    last_access_ = volume.voxel_access();
    return totals;
  }

  engine::PoolAccess last_access_ = engine::PoolAccess::Bound;  // the voxel pool's, after the last frame

  void compare(const engine::SparseVolume& volume, const reference::BlockMap& truth, int frame) {
    const auto blocks = volume.download_blocks();
    ASSERT_EQ(blocks.size(), truth.blocks.size()) << "allocated block count differs after frame " << frame;
    float worst_tsdf = 0, worst_weight = 0;
    int color_mismatch = 0;
    for (const auto& b : blocks) {
      auto it = truth.blocks.find({b.coord.x, b.coord.y, b.coord.z});
      ASSERT_NE(it, truth.blocks.end()) << "GPU allocated block (" << b.coord.x << "," << b.coord.y << ","
                                        << b.coord.z << ") the reference did not, frame " << frame;
      for (uint32_t i = 0; i < engine::kBlockVoxels; ++i) {
        const auto& g = b.voxels[i];
        const auto& c = it->second[i];
        worst_tsdf = std::max(worst_tsdf, std::abs(g.tsdf - c.tsdf));
        worst_weight = std::max(worst_weight, std::abs(g.weight - c.weight));
        const uint8_t rgb[3] = {uint8_t(g.rgba & 0xFF), uint8_t((g.rgba >> 8) & 0xFF), uint8_t((g.rgba >> 16) & 0xFF)};
        if (rgb[0] != c.color[0] || rgb[1] != c.color[1] || rgb[2] != c.color[2]) ++color_mismatch;
      }
    }
    EXPECT_LE(worst_tsdf, 1e-5f) << "frame " << frame;
    EXPECT_LE(worst_weight, 1e-5f) << "frame " << frame;
    EXPECT_EQ(color_mismatch, 0) << "frame " << frame;
  }
};

TEST_F(TsdfFusion, MatchesReferenceOnCleanDepth) {
  TsdfParams params;
  params.gc_every_frames = 0;
  fuse_and_compare(params, 6, 0.0, {});
}

TEST_F(TsdfFusion, MatchesReferenceWithoutColour) {
  // Depth-only frames take the integration variant without colour; the
  // voxels' colours stay zero on both sides.
  TsdfParams params;
  params.gc_every_frames = 0;
  fuse_and_compare(params, 4, 0.002, {}, false);
}

TEST_F(TsdfFusion, MatchesReferenceWithNoiseWeightCapAndCollection) {
  TsdfParams params;
  params.voxel_size = 0.03f;
  params.truncation_voxels = 3.0f;
  params.max_weight = 3.0f;
  params.gc_every_frames = 2;
  params.depth_max = 2.5f;
  const auto totals = fuse_and_compare(params, 7, 0.004, {});
  EXPECT_GT(totals.freed_blocks, 0u) << "collection should free the blocks noise allocated";
}

TEST_F(TsdfFusion, MatchesReferenceWithWideTruncation) {
  // Bands three blocks long: the allocation walks past its four unrolled DDA
  // steps into the loop, and a run's blocks leave its gathering box.
  TsdfParams params;
  params.truncation_voxels = 12.0f;
  params.gc_every_frames = 0;
  fuse_and_compare(params, 4, 0.002, {});
}

TEST_F(TsdfFusion, MatchesReferenceWhileTableAndPoolGrow) {
  // Tiny initial table and pool: the first frame overflows both, forcing an
  // in-pass rehash and pool growth.
  TsdfParams params;
  params.voxel_size = 0.01f;
  params.gc_every_frames = 0;
  engine::SparseVolumeParams vp;
  vp.initial_table_entries = 64;
  vp.initial_blocks = 16;
  vp.blocks_per_page = 2048;  // the frames' blocks span several pages
  const auto totals = fuse_and_compare(params, 3, 0.0, vp);
  EXPECT_GT(totals.rehashes, 0u) << "the first frame should overflow the 64-entry table";
}

// The voxel pool reached each way the pools allow (engine/map/block_pool.h):
// one page through its bindings, one page larger than a binding (texel
// reads, writes by address) and many pages by address, with collection.
TEST_F(TsdfFusion, MatchesReferenceInEveryPoolAccess) {
  TsdfParams params;
  params.voxel_size = 0.01f;
  params.gc_every_frames = 2;
  engine::SparseVolumeParams bound;
  fuse_and_compare(params, 4, 0.002, bound);
  EXPECT_EQ(last_access_, engine::PoolAccess::Bound);
  engine::SparseVolumeParams one_large_page;
  one_large_page.max_bound_page_bytes = 64 * engine::kBlockBytes;  // the first page is past it
  fuse_and_compare(params, 4, 0.002, one_large_page);
  EXPECT_EQ(last_access_, engine::PoolAccess::TexelsAndAddresses);
  engine::SparseVolumeParams many_pages;
  many_pages.blocks_per_page = 128;
  many_pages.initial_blocks = 64;
  fuse_and_compare(params, 4, 0.002, many_pages);
  EXPECT_EQ(last_access_, engine::PoolAccess::Addresses);
}

TEST_F(TsdfFusion, RunFailsClearlyPastTheMemoryBudget) {
  TsdfParams params;
  params.voxel_size = 0.01f;
  engine::SparseVolumeParams vp;
  vp.voxel_size = params.voxel_size;
  vp.initial_blocks = 64;
  vp.initial_table_entries = 256;
  vp.max_memory_bytes = 2u << 20;  // 2 MiB: a few hundred blocks
  engine::SparseVolume volume(ctx(), vp);
  engine::TsdfIntegrator fusion(ctx(), volume, params);
  TinyScene scene;
  const engine::PinholeIntrinsics k{150.0f, 150.0f, 79.5f, 59.5f};
  const RenderedFrame r = render(scene, k, 160, 120, simulation::look_at({1.5, 0.5, 1.0}, {0.2, 0.1, 0.2}), 0.0, 1);
  FusionFrame f;
  f.width = 160;
  f.height = 120;
  f.depth = r.depth.data();
  f.intrinsics = k;
  f.camera_to_world = r.pose;
  try {
    fusion.integrate(f);
    FAIL() << "expected the memory budget to stop the run";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-memory"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace semfuse::test
