// Semantic fusion on the GPU against its plain CPU twin (eq. 1-4 of seed
// 002): after every frame, the same blocks with confidences within 1e-3 and
// the same weights and observation counts.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <tuple>

#include "engine/fusion/semantic_fusion.h"
#include "engine/fusion/tsdf_integrator.h"
#include "engine/map/sparse_volume.h"
#include "engine/mesh/marching_cubes.h"
#include "host/simulation/analytic_scene.h"
#include "host/simulation/handheld_trajectory.h"
#include "host/simulation/rgbd_renderer.h"
#include "tests/reference/semantic_fusion_reference.h"
#include "tests/reference/tsdf_fusion_reference.h"
#include "tests/support/gpu.h"
#include "tests/support/rendered_frames.h"

namespace semfuse::test {
namespace {

using engine::SemanticParams;
using engine::TsdfParams;

struct Totals {
  uint32_t listed_frames = 0;    // frames listed in the integration pass
  uint32_t deferred_frames = 0;  // frames listed after it, the work list too small for them
  size_t compared_voxels = 0;
  size_t observed_voxels = 0;
  uint32_t freed_blocks = 0;
  uint32_t semantic_pages = 0;  // at the end
  uint32_t voxel_pages = 0;
  engine::PoolAccess semantic_access = engine::PoolAccess::Bound;
  engine::PoolAccess voxel_access = engine::PoolAccess::Bound;
};

class SemanticFusion : public GpuTest {
 protected:
  Totals fuse_and_compare(const TsdfParams& tsdf, const SemanticParams& sem, int frames, double noise,
                          uint32_t voxel_blocks_per_page = 0, uint64_t voxel_max_bound_bytes = 0) {
    const auto scene = simulation::AnalyticScene::box_room();
    const auto camera = simulation::PinholeCamera::with_fov(160, 120, 60.0);
    const auto poses = simulation::handheld_trajectory(scene, frames, 11);
    engine::SparseVolumeParams vp;
    vp.voxel_size = tsdf.voxel_size;
    if (voxel_blocks_per_page > 0) {  // a pool that starts small and grows over several pages
      vp.blocks_per_page = voxel_blocks_per_page;
      vp.initial_blocks = voxel_blocks_per_page / 2;
    }
    vp.max_bound_page_bytes = voxel_max_bound_bytes;
    engine::SparseVolume volume(ctx(), vp);
    engine::SemanticFusion gpu_sem(ctx(), volume, sem);
    engine::TsdfIntegrator gpu_tsdf(ctx(), volume, tsdf, {&gpu_sem});
    reference::TsdfFusionReference cpu_tsdf(tsdf);
    reference::SemanticFusionReference cpu_sem(tsdf, sem);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    simulation::DepthNoise depth_noise;
    if (noise > 0) depth_noise = simulation::DepthNoise::kinect_like();
    Totals totals;

    for (int i = 0; i < frames; ++i) {
      const simulation::RgbdFrame r =
          simulation::render_rgbd(scene, camera, poses[i], depth_noise, simulation::frame_seed(11, i), 1);
      const engine::FusionFrame f = fusion_frame(r, camera);
      // Confidences peaked on a class tied to the object seen, with noise;
      // random per-pixel reliabilities.
      const size_t pixels = size_t(r.width) * r.height;
      std::vector<float> conf(pixels * sem.class_count), wd(pixels), wb(pixels);
      for (size_t p = 0; p < pixels; ++p) {
        float sum = 0;
        for (uint32_t c = 0; c < sem.class_count; ++c) sum += conf[p * sem.class_count + c] = 0.2f * unit(rng);
        conf[p * sem.class_count + r.object_ids[p] % sem.class_count] += 1.0f;
        sum += 1.0f;
        for (uint32_t c = 0; c < sem.class_count; ++c) conf[p * sem.class_count + c] /= sum;
        wd[p] = unit(rng) < 0.05f ? 0.0f : unit(rng);
        if (unit(rng) < 0.1f) {  // no information: must change nothing
          for (uint32_t c = 0; c < sem.class_count; ++c) conf[p * sem.class_count + c] = 0.0f;
        }
        wb[p] = unit(rng) < 0.8f ? 1.0f : unit(rng);
      }
      engine::SemanticFrame sf;
      sf.width = r.width;
      sf.height = r.height;
      sf.confidences = conf.data();
      sf.depth_weight = wd.data();
      sf.boundary_weight = wb.data();

      gpu_sem.stage(sf);
      const auto stats = gpu_tsdf.integrate(f);
      totals.freed_blocks += stats.freed_blocks;
      // The first frame finds the work list at its smallest and is listed
      // after it is integrated; later ones are listed in the pass.
      ++(stats.layers_deferred ? totals.deferred_frames : totals.listed_frames);
      EXPECT_GT(stats.layer_quads, 0u) << "frame " << i;
      if (i == 0) {
        EXPECT_TRUE(stats.layers_deferred);
      }
      cpu_tsdf.integrate(f);
      cpu_sem.integrate(f, engine::quantize_semantic_pixels(sf, sem.class_count), cpu_tsdf);
      compare(gpu_sem.download_blocks(), cpu_sem, sem.class_count, i, totals);
      if (HasFailure()) break;
    }
    totals.semantic_pages = gpu_sem.page_count();
    totals.voxel_pages = volume.page_count();
    totals.semantic_access = gpu_sem.access();
    totals.voxel_access = volume.voxel_access();
    return totals;
  }

  void compare(const std::vector<engine::SemanticBlock>& gpu, const reference::SemanticFusionReference& cpu,
               uint32_t classes, int frame, Totals& totals) {
    ASSERT_EQ(gpu.size(), cpu.blocks().size()) << "block count after frame " << frame;
    float worst_conf = 0, worst_weight = 0;
    for (const auto& b : gpu) {
      auto it = cpu.blocks().find({b.coord.x, b.coord.y, b.coord.z});
      ASSERT_NE(it, cpu.blocks().end()) << "frame " << frame;
      for (uint32_t v = 0; v < engine::kBlockVoxels; ++v) {
        const reference::SemanticVoxel& c = it->second[v];
        ASSERT_EQ(b.observations[v], c.observations) << "frame " << frame << " voxel " << v;
        worst_weight = std::max({worst_weight, std::abs(b.other_weight[v] - c.other_weight),
                                 std::abs(b.layout_weight[v] - c.layout_weight)});
        for (uint32_t m = 0; m < classes; ++m) {
          worst_conf = std::max(worst_conf, std::abs(b.confidences[v * classes + m] - c.confidences[m] / 65535.0f));
        }
        ++totals.compared_voxels;
        if (c.observations > 0) ++totals.observed_voxels;
      }
    }
    EXPECT_LE(worst_conf, 1e-3f) << "frame " << frame;
    EXPECT_LE(worst_weight, 1e-4f) << "frame " << frame;
  }
};

// ScanNet's 20 classes with wall and floor first, as the layout classes.
SemanticParams twenty_classes() {
  SemanticParams sem;
  sem.class_count = 20;
  sem.wall_class = 0;
  sem.floor_class = 1;
  return sem;
}

TEST_F(SemanticFusion, TwentyClassesMatchTheReference) {
  TsdfParams tsdf;
  tsdf.voxel_size = 0.04f;
  tsdf.gc_every_frames = 0;
  const SemanticParams sem = twenty_classes();
  const Totals t = fuse_and_compare(tsdf, sem, 5, 0.0);
  EXPECT_GT(t.observed_voxels, 10000u);
  EXPECT_EQ(t.deferred_frames, 1u);
  EXPECT_EQ(t.listed_frames, 4u);
}

TEST_F(SemanticFusion, OddAndLargeClassCountsAndCollection) {
  TsdfParams tsdf;
  tsdf.voxel_size = 0.05f;
  tsdf.gc_every_frames = 2;  // freed slots are reused: their state must start over
  SemanticParams three;
  three.class_count = 3;
  three.wall_class = 2;
  three.band_voxels = 1.5f;  // narrower than the truncation band
  const Totals a = fuse_and_compare(tsdf, three, 6, 1.0);
  EXPECT_GT(a.freed_blocks, 0u);
  SemanticParams many;
  many.class_count = 64;
  fuse_and_compare(tsdf, many, 3, 0.0);
}

// Class state spread over many pages, as a large scan's is (39,945 blocks a
// page at 20 classes): each pass finds a slot's page in its pool's page
// table, and the pool's growth moves the last page's state into a larger
// one. Small pages on both pools make a small scene use more than the 8
// pages the pools were once limited to (one binding each, reached through
// at most 32 pushed descriptors), with blocks freed and their slots reused.
TEST_F(SemanticFusion, StateAcrossPagesMatchesTheReference) {
  TsdfParams tsdf;
  tsdf.voxel_size = 0.04f;
  tsdf.gc_every_frames = 2;
  SemanticParams sem = twenty_classes();
  sem.blocks_per_page = 50;
  const Totals t = fuse_and_compare(tsdf, sem, 6, 1.0, /*voxel_blocks_per_page=*/64);
  constexpr uint32_t kOldPageLimit = 8;
  EXPECT_GT(t.semantic_pages, kOldPageLimit);
  EXPECT_GT(t.voxel_pages, kOldPageLimit);
  EXPECT_EQ(t.semantic_access, engine::PoolAccess::Addresses);
  EXPECT_EQ(t.voxel_access, engine::PoolAccess::Addresses);
  EXPECT_GT(t.freed_blocks, 0u);
  EXPECT_GT(t.observed_voxels, 10000u);
}

// Both pools of one page larger than a storage binding (the class state of
// a large scan at 20 classes is, past 5,041 blocks on lavapipe): reads
// through the page's texel view, writes through its address.
TEST_F(SemanticFusion, StateInOneLargePageMatchesTheReference) {
  TsdfParams tsdf;
  tsdf.voxel_size = 0.04f;
  tsdf.gc_every_frames = 2;
  SemanticParams sem = twenty_classes();
  sem.max_bound_page_bytes = 16 * engine::SemanticFusion::block_bytes_for(sem);
  const Totals t = fuse_and_compare(tsdf, sem, 5, 1.0, 0, 16 * engine::kBlockBytes);
  EXPECT_EQ(t.semantic_pages, 1u);
  EXPECT_EQ(t.semantic_access, engine::PoolAccess::TexelsAndAddresses);
  EXPECT_EQ(t.voxel_access, engine::PoolAccess::TexelsAndAddresses);
  EXPECT_GT(t.observed_voxels, 10000u);
}

// A slot freed and given to a new block must not carry the old block's
// state: fuse a frame, erase every block, fuse the same frame again, and the
// state is that of one fusion, not two.
TEST_F(SemanticFusion, ReusedSlotsStartOver) {
  TsdfParams tsdf;
  tsdf.voxel_size = 0.05f;
  tsdf.gc_every_frames = 0;
  SemanticParams sem;
  sem.class_count = 5;
  const auto scene = simulation::AnalyticScene::box_room();
  const auto camera = simulation::PinholeCamera::with_fov(160, 120, 60.0);
  const auto pose = simulation::handheld_trajectory(scene, 4, 3)[1];
  const simulation::RgbdFrame r = simulation::render_rgbd(scene, camera, pose, {}, 1, 1);
  const engine::FusionFrame f = fusion_frame(r, camera);
  const size_t pixels = size_t(r.width) * r.height;
  std::vector<float> conf(pixels * 5, 0.0f), wd(pixels, 0.5f);
  for (size_t p = 0; p < pixels; ++p) conf[p * 5 + r.object_ids[p] % 5] = 1.0f;
  engine::SemanticFrame sf;
  sf.width = r.width;
  sf.height = r.height;
  sf.confidences = conf.data();
  sf.depth_weight = wd.data();

  engine::SparseVolumeParams vp;
  vp.voxel_size = tsdf.voxel_size;
  engine::SparseVolume volume(ctx(), vp);
  engine::SemanticFusion gpu_sem(ctx(), volume, sem);
  engine::TsdfIntegrator gpu_tsdf(ctx(), volume, tsdf, {&gpu_sem});
  gpu_sem.stage(sf);
  gpu_tsdf.integrate(f);
  const auto once = gpu_sem.download_blocks();
  ASSERT_FALSE(once.empty());

  std::vector<engine::BlockCoord> coords;
  for (const auto& b : once) coords.push_back(b.coord);
  struct Key4 {
    int32_t x, y, z, w;
  };
  std::vector<Key4> keys;
  for (const auto& c : coords) keys.push_back({c.x, c.y, c.z, 0});
  engine::vk::Buffer key_buffer(ctx(), keys.size() * sizeof(Key4), engine::vk::MemoryUse::Device, "keys");
  engine::vk::upload(ctx(), key_buffer, keys.data(), keys.size() * sizeof(Key4));
  engine::vk::CommandRecorder rec(ctx());
  rec.begin();
  volume.record_reset_pass_counters(rec);
  rec.barrier();
  volume.record_erase_keys(rec, key_buffer, static_cast<uint32_t>(keys.size()));
  volume.record_counters_readback(rec);
  rec.submit_and_wait();
  volume.note_freed(volume.last_counters().freed_count);
  ASSERT_TRUE(volume.download_block_slots().empty());

  gpu_sem.stage(sf);
  gpu_tsdf.integrate(f);
  const auto again = gpu_sem.download_blocks();
  ASSERT_EQ(again.size(), once.size());
  std::map<std::tuple<int, int, int>, const engine::SemanticBlock*> by_coord;
  for (const auto& b : once) by_coord[{b.coord.x, b.coord.y, b.coord.z}] = &b;
  size_t observed = 0;
  for (const auto& b : again) {
    const engine::SemanticBlock& first = *by_coord.at({b.coord.x, b.coord.y, b.coord.z});
    EXPECT_EQ(b.observations, first.observations);
    EXPECT_EQ(b.confidences, first.confidences);
    for (float n : b.observations) observed += n > 0;
  }
  EXPECT_GT(observed, 1000u);
}

// The frame fused must be the frame staged: semantics of another size are
// refused before anything runs, and a layer of another volume when the
// integrator is built.
TEST_F(SemanticFusion, IntegrationChecksTheStagedSemantics) {
  TsdfParams tsdf;
  tsdf.voxel_size = 0.05f;
  SemanticParams sem;
  sem.class_count = 4;
  const auto scene = simulation::AnalyticScene::box_room();
  const auto camera = simulation::PinholeCamera::with_fov(80, 60, 60.0);
  const auto pose = simulation::handheld_trajectory(scene, 2, 3)[0];
  const simulation::RgbdFrame r = simulation::render_rgbd(scene, camera, pose, {}, 1, 1);
  const engine::FusionFrame f = fusion_frame(r, camera);
  std::vector<float> conf(size_t(r.width) * r.height * 4, 0.25f), wd(size_t(r.width) * r.height, 1.0f);
  engine::SemanticFrame sf;
  sf.width = r.width / 2;  // half the frame
  sf.height = r.height;
  sf.confidences = conf.data();
  sf.depth_weight = wd.data();

  engine::SparseVolumeParams vp;
  vp.voxel_size = tsdf.voxel_size;
  engine::SparseVolume volume(ctx(), vp), other(ctx(), vp);
  engine::SemanticFusion gpu_sem(ctx(), volume, sem), other_sem(ctx(), other, sem);
  engine::TsdfIntegrator gpu_tsdf(ctx(), volume, tsdf, {&gpu_sem});
  try {
    gpu_tsdf.integrate(f);  // nothing staged yet
    FAIL() << "integrated without staged semantics";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("staged semantics are 0x0"), std::string::npos) << e.what();
  }
  gpu_sem.stage(sf);
  try {
    gpu_tsdf.integrate(f);
    FAIL() << "integrated semantics of another size";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the frame is 80x60"), std::string::npos) << e.what();
  }
  EXPECT_THROW(engine::TsdfIntegrator(ctx(), volume, tsdf, {&gpu_sem, &other_sem}), std::invalid_argument);
  sf.width = r.width;
  gpu_sem.stage(sf);
  EXPECT_GT(gpu_tsdf.integrate(f).touched_blocks, 0u);
}

// Marching cubes carries the confidences to the vertices: each vertex's
// class confidences and reliability are its edge's two voxels' interpolated
// like its position (checked against the downloaded voxel state), read from
// one page of class state through its bindings, one page larger than a
// binding, or several pages, and the geometry is that of the plain
// extraction.
enum class MeshPages { One, OneLarge, Several };
class SemanticMesh : public SemanticFusion, public ::testing::WithParamInterface<MeshPages> {};

TEST_P(SemanticMesh, VerticesInterpolateTheirEdgesVoxels) {
  TsdfParams tsdf;
  tsdf.voxel_size = 0.05f;
  tsdf.gc_every_frames = 0;
  SemanticParams sem;
  sem.class_count = 7;
  if (GetParam() == MeshPages::Several) sem.blocks_per_page = 150;
  if (GetParam() == MeshPages::OneLarge) sem.max_bound_page_bytes = 16 * engine::SemanticFusion::block_bytes_for(sem);
  const auto scene = simulation::AnalyticScene::box_room();
  const auto camera = simulation::PinholeCamera::with_fov(160, 120, 60.0);
  const auto poses = simulation::handheld_trajectory(scene, 3, 4);
  engine::SparseVolumeParams vp;
  vp.voxel_size = tsdf.voxel_size;
  if (GetParam() == MeshPages::Several) vp.initial_blocks = 150;  // the pool grows over the pages
  engine::SparseVolume volume(ctx(), vp);
  engine::SemanticFusion gpu_sem(ctx(), volume, sem);
  engine::TsdfIntegrator gpu_tsdf(ctx(), volume, tsdf, {&gpu_sem});
  for (const auto& pose : poses) {
    const simulation::RgbdFrame r = simulation::render_rgbd(scene, camera, pose, {}, 1, 1);
    const engine::FusionFrame f = fusion_frame(r, camera);
    const size_t pixels = size_t(r.width) * r.height;
    std::vector<float> conf(pixels * 7, 0.0f), wd(pixels);
    for (size_t p = 0; p < pixels; ++p) {
      conf[p * 7 + r.object_ids[p] % 7] = 0.8f;
      conf[p * 7 + (r.object_ids[p] + 1) % 7] = 0.2f;
      wd[p] = 0.25f + 0.5f * float(p % 3);
    }
    engine::SemanticFrame sf;
    sf.width = r.width;
    sf.height = r.height;
    sf.confidences = conf.data();
    sf.depth_weight = wd.data();
    gpu_sem.stage(sf);
    gpu_tsdf.integrate(f);
  }
  engine::MarchingCubes mc(ctx(), volume, 1 << 16);  // small chunks: several emit chunks
  const engine::TriangleMesh plain = mc.extract();
  engine::MeshExtractionStats stats;
  const engine::TriangleMesh mesh = mc.extract({&gpu_sem}, &stats);
  EXPECT_GT(stats.chunks, 1u);
  if (GetParam() == MeshPages::Several) {
    EXPECT_GE(gpu_sem.page_count(), 3u);
    EXPECT_EQ(gpu_sem.access(), engine::PoolAccess::Addresses);
  } else {
    EXPECT_EQ(gpu_sem.page_count(), 1u);
    EXPECT_EQ(gpu_sem.access(), GetParam() == MeshPages::One ? engine::PoolAccess::Bound
                                                             : engine::PoolAccess::TexelsAndAddresses);
  }
  ASSERT_GT(mesh.vertex_count(), 1000u);
  EXPECT_EQ(mesh.positions, plain.positions);
  EXPECT_EQ(mesh.indices, plain.indices);
  ASSERT_EQ(mesh.class_count, 7u);
  ASSERT_EQ(mesh.class_confidences.size(), mesh.vertex_count() * 7);
  ASSERT_EQ(mesh.reliability.size(), mesh.vertex_count());

  // Voxel state by global voxel coordinate.
  std::map<std::tuple<int, int, int>, std::pair<const engine::SemanticBlock*, int>> voxels;
  const auto blocks = gpu_sem.download_blocks();
  for (const auto& b : blocks) {
    for (int v = 0; v < 512; ++v) {
      voxels[{b.coord.x * 8 + v % 8, b.coord.y * 8 + (v / 8) % 8, b.coord.z * 8 + v / 64}] = {&b, v};
    }
  }
  size_t checked = 0, labelled = 0;
  for (size_t i = 0; i < mesh.vertex_count(); i += 3) {
    // The vertex lies on an edge along the one axis where it is not on the grid.
    float g[3];
    int axis = -1;
    for (int k = 0; k < 3; ++k) {
      g[k] = mesh.positions[3 * i + k] / tsdf.voxel_size;
      if (std::abs(g[k] - std::round(g[k])) > 1e-3f) axis = k;
    }
    if (axis < 0) continue;  // on a voxel: t is 0 or 1, either end could be the edge's
    int a[3] = {int(std::round(g[0])), int(std::round(g[1])), int(std::round(g[2]))};
    a[axis] = int(std::floor(g[axis]));
    int b[3] = {a[0], a[1], a[2]};
    b[axis] += 1;
    const float t = g[axis] - float(a[axis]);
    const auto& va = voxels.at({a[0], a[1], a[2]});
    const auto& vb = voxels.at({b[0], b[1], b[2]});
    for (uint32_t c = 0; c < 7; ++c) {
      const float expected = (1 - t) * va.first->confidences[va.second * 7 + c] + t * vb.first->confidences[vb.second * 7 + c];
      ASSERT_NEAR(mesh.class_confidences[i * 7 + c], expected, 2e-3f) << "vertex " << i << " class " << c;
    }
    const auto mean = [](const std::pair<const engine::SemanticBlock*, int>& v) {
      const float n = v.first->observations[v.second];
      return n > 0 ? v.first->other_weight[v.second] / n : 0.0f;
    };
    ASSERT_NEAR(mesh.reliability[i], (1 - t) * mean(va) + t * mean(vb), 2e-3f);
    ++checked;
    float sum = 0;
    for (uint32_t c = 0; c < 7; ++c) sum += mesh.class_confidences[i * 7 + c];
    if (sum > 0.5f) ++labelled;
  }
  EXPECT_GT(checked, 300u);
  EXPECT_GT(labelled, checked / 2) << "most surface vertices should carry observed semantics";
}

INSTANTIATE_TEST_SUITE_P(Pages, SemanticMesh, ::testing::Values(MeshPages::One, MeshPages::OneLarge, MeshPages::Several),
                         [](const ::testing::TestParamInfo<MeshPages>& info) {
                           return info.param == MeshPages::One        ? std::string("OnePage")
                                  : info.param == MeshPages::OneLarge ? std::string("OneLargePage")
                                                                      : std::string("SeveralPages");
                         });

// --max-memory bounds the volume with its semantics: the class state of
// every pool block counts against the budget, which at 20 classes is 6.5
// times the voxels' own memory.
TEST_F(SemanticFusion, ClassStateCountsAgainstTheMemoryBudget) {
  engine::SparseVolumeParams vp;
  vp.voxel_size = 0.02f;
  vp.initial_blocks = 128;
  vp.initial_table_entries = 256;
  vp.max_memory_bytes = 3u << 20;  // 128 blocks' voxels fit; their 20-class state does not
  SemanticParams sp;
  sp.class_count = 20;
  const uint64_t per_block = engine::SemanticFusion::block_bytes_for(sp);
  EXPECT_GT(per_block * 128, vp.max_memory_bytes);

  engine::SparseVolume geometry_sized(ctx(), vp);
  ASSERT_EQ(geometry_sized.block_capacity(), 128u);
  try {
    engine::SemanticFusion semantics(ctx(), geometry_sized, sp);
    FAIL() << "128 blocks with their class state should be over the budget";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-memory"), std::string::npos) << e.what();
  }

  // Told of the state up front (as a reconstruction is), the pool starts
  // smaller, and it grows only while voxels and class state fit.
  vp.attached_bytes_per_block = per_block;
  engine::SparseVolume volume(ctx(), vp);
  engine::SemanticFusion semantics(ctx(), volume, sp);
  const auto within_budget = [&] {
    return volume.device_bytes() + uint64_t(volume.block_capacity()) * per_block <= vp.max_memory_bytes;
  };
  const uint32_t start = volume.block_capacity();
  EXPECT_LT(start, 128u);
  EXPECT_TRUE(within_budget());
  volume.reserve_headroom(1000, int32_t(start));
  EXPECT_GT(volume.block_capacity(), start) << "room left in the budget should be used";
  EXPECT_TRUE(within_budget());
  try {
    volume.reserve_free_blocks(1000, int32_t(volume.block_capacity()));
    FAIL() << "1000 blocks with their class state should be over the budget";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-memory"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(within_budget());
}

TEST(SemanticParams, RejectsBadClassCounts) {
  SemanticParams p;
  p.class_count = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.class_count = 65;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.class_count = 4;
  p.wall_class = 4;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::test
