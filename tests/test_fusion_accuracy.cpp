// End-to-end geometry: depth frames ray-cast on the CPU from an analytic room
// (host/simulation/analytic_scene), fused on the GPU and meshed; the mesh must
// lie within half a voxel (mean) of the exact surface, with and without
// realistic sensor noise.
#include <gtest/gtest.h>

#include <cstdio>

#include "engine/fusion/tsdf_integrator.h"
#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/handheld_trajectory.h"
#include "host/simulation/rgbd_renderer.h"
#include "tests/support/gpu.h"
#include "tests/support/rendered_frames.h"

namespace semfuse::test {
namespace {

struct AccuracyResult {
  double mean_voxels = 0;
  double within_one_voxel = 0;  // fraction of vertices
  size_t vertices = 0;
};

class FusionAccuracy : public GpuTest {
 protected:
  AccuracyResult fuse_room(const simulation::DepthNoise& noise, int frames) {
    const auto scene = simulation::AnalyticScene::box_room();
    const auto camera = simulation::PinholeCamera::with_fov(320, 240, 60.0);
    const auto poses = simulation::handheld_trajectory(scene, frames, 5);

    engine::TsdfParams params;  // defaults: 2 cm voxels, 4-voxel band, 0.1 .. 4 m
    engine::SparseVolumeParams vp;
    vp.voxel_size = params.voxel_size;
    engine::SparseVolume volume(ctx(), vp);
    engine::TsdfIntegrator fusion(ctx(), volume, params);
    for (int i = 0; i < frames; ++i) {
      const auto frame = simulation::render_rgbd(scene, camera, poses[i], noise, simulation::frame_seed(5, i));
      const std::vector<uint32_t> rgba = engine::pack_rgba(frame.rgb.data(), frame.rgb.size() / 3);
      fusion.integrate(fusion_frame(frame, camera, &rgba));
    }
    engine::MarchingCubes mc(ctx(), volume);
    const engine::TriangleMesh mesh = mc.extract();
    AccuracyResult r;
    r.vertices = mesh.vertex_count();
    size_t close = 0;
    double sum = 0;
    for (size_t v = 0; v < mesh.vertex_count(); ++v) {
      const Eigen::Vector3d p(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
      const double d = scene.distance_to_surface(p) / params.voxel_size;
      sum += d;
      if (d <= 1.0) ++close;
    }
    if (r.vertices) {
      r.mean_voxels = sum / r.vertices;
      r.within_one_voxel = double(close) / r.vertices;
    }
    std::printf("fusion accuracy: %zu vertices, mean distance %.3f voxels, %.1f%% within one voxel\n", r.vertices,
                r.mean_voxels, 100.0 * r.within_one_voxel);
    return r;
  }
};

TEST_F(FusionAccuracy, CleanDepthGivesMeshWithinHalfAVoxel) {
  simulation::DepthNoise noise;  // exact depth, rounded to millimetres
  const AccuracyResult r = fuse_room(noise, 40);
  ASSERT_GT(r.vertices, 20000u);
  EXPECT_LE(r.mean_voxels, 0.5);
}

TEST_F(FusionAccuracy, NoisyDepthGivesMeshWithinHalfAVoxel) {
  const AccuracyResult r = fuse_room(simulation::DepthNoise::kinect_like(), 40);
  ASSERT_GT(r.vertices, 20000u);
  EXPECT_LE(r.mean_voxels, 0.5);
}

}  // namespace
}  // namespace semfuse::test
