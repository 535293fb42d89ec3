// The compute layer end to end: pipeline from embedded SPIR-V, push
// constants, a dispatch, a readback and timestamps; and that lavapipe's
// plain float ops round like the CPU's (the CPU references depend on it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/staged_buffer.h"
#include "engine/vk/vk_passes.h"
#include "host/cli/validation_status.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

using engine::vk::Buffer;
using engine::vk::CommandRecorder;
using engine::vk::ComputePipeline;
using engine::vk::MemoryUse;

using FillPush = engine::vk_passes::FillSequencePush;

class VkSmoke : public GpuTest {};

TEST_F(VkSmoke, DispatchWritesBitExactFloats) {
  ComputePipeline pipeline(ctx(), engine::vk_passes::kFillSequence);
  const uint32_t n = 100000;
  Buffer out(ctx(), n * sizeof(float), MemoryUse::Device, "out");
  CommandRecorder rec(ctx());
  FillPush push{0.7311f, 3.1f, -0.123f, n};
  rec.begin();
  rec.mark("fill");
  rec.dispatch(pipeline, engine::vk::PassResources().set("Out", out.whole()), push, engine::vk::grid_for(ctx(), n, 64));
  rec.host_barrier();
  rec.submit_and_wait();
  std::vector<float> got(n);
  engine::vk::download(ctx(), out, got.data(), n * sizeof(float));
  int mismatches = 0;
  for (uint32_t i = 0; i < n; ++i) {
    volatile float x = push.a * static_cast<float>(i);
    volatile float y = x / push.b;
    volatile float w = y * push.a;
    volatile float z = w + push.c;
    if (got[i] != z) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0);
  if (ctx().limits().timestamps_supported) {
    ASSERT_EQ(rec.stage_times().size(), 1u);
    EXPECT_EQ(rec.stage_times()[0].stage, "fill");
    EXPECT_GE(rec.stage_times()[0].milliseconds, 0.0);
  }
}

// Timestamps can be switched off between submissions (per-frame work
// samples them): a recording without them reports no stage times, the next
// one with them does again.
TEST_F(VkSmoke, TimingCanBeSwitchedOffBetweenSubmissions) {
  if (!ctx().limits().timestamps_supported) GTEST_SKIP() << "no timestamps on this queue";
  ComputePipeline pipeline(ctx(), engine::vk_passes::kFillSequence);
  Buffer out(ctx(), 1024 * sizeof(float), MemoryUse::Device, "out");
  CommandRecorder rec(ctx());
  const FillPush push{1.0f, 2.0f, 3.0f, 1024};
  for (bool timed : {false, true, false}) {
    rec.set_timing(timed);
    rec.begin();
    rec.mark("fill");
    rec.dispatch(pipeline, engine::vk::PassResources().set("Out", out.whole()), push, engine::vk::grid_for(ctx(), 1024, 64));
    EXPECT_THROW(rec.set_timing(!timed), std::logic_error);
    rec.submit_and_wait();
    EXPECT_EQ(rec.stage_times().size(), timed ? 1u : 0u) << (timed ? "timed" : "untimed");
  }
}

// A texel view addresses at most maxTexelBufferElements texels; a buffer
// past that is refused with an error naming it, not bound half-visible.
TEST_F(VkSmoke, TexelViewRefusesBuffersPastTheTexelLimit) {
  const uint64_t texels = uint64_t(ctx().limits().max_texel_buffer_elements) + 1;
  if (texels > ctx().limits().max_buffer_size) GTEST_SKIP() << "the device cannot allocate a buffer that large";
  Buffer big(ctx(), texels, MemoryUse::Device, "oversized texels");
  try {
    engine::vk::TexelView view(ctx(), big, VK_FORMAT_R8_UINT, 1);
    FAIL() << "no error for " << texels << " texels";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("oversized texels"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("texel"), std::string::npos) << e.what();
  }
  Buffer small(ctx(), 4096, MemoryUse::Device, "small texels");
  engine::vk::TexelView view(ctx(), small, VK_FORMAT_R32_UINT, 4);
  EXPECT_EQ(view.binding().buffer, small.handle());
  EXPECT_NE(view.binding().view, VkBufferView(VK_NULL_HANDLE));
}

// SEMFUSE_UNMAPPED_DEVICE_MEMORY=1 (the *.unmapped_device_memory entries of
// ctest) leaves device buffers unmapped, as a discrete GPU's are: uploads
// and readbacks then take their staging paths, and a staged buffer gets its
// staging twin. The bytes come back the same either way.
TEST_F(VkSmoke, DeviceBuffersFollowTheMappingSetting) {
  const uint32_t n = 4096;
  Buffer plain(ctx(), n * sizeof(uint32_t), MemoryUse::Device, "plain");
  engine::vk::StagedBuffer staged(ctx(), n * sizeof(uint32_t), "staged");
  if (!ctx().maps_device_memory()) {
    EXPECT_EQ(plain.mapped(), nullptr);
    EXPECT_EQ(staged.device().mapped(), nullptr);
  }
  EXPECT_NE(staged.host_data(), nullptr);
  if (ctx().maps_device_memory() && ctx().is_cpu_device()) {
    EXPECT_EQ(staged.host_data(), staged.device().mapped());
  }

  std::vector<uint32_t> values(n), back(n, 0);
  for (uint32_t i = 0; i < n; ++i) values[i] = i * 2654435761u;
  engine::vk::upload(ctx(), plain, values.data(), n * sizeof(uint32_t));
  engine::vk::download(ctx(), plain, back.data(), n * sizeof(uint32_t));
  EXPECT_EQ(back, values);

  std::memcpy(staged.host_data(), values.data(), n * sizeof(uint32_t));
  CommandRecorder rec(ctx());
  rec.begin();
  staged.record_upload(rec, n * sizeof(uint32_t));
  rec.submit_and_wait();
  std::fill(back.begin(), back.end(), 0u);
  engine::vk::download(ctx(), staged.device(), back.data(), n * sizeof(uint32_t));
  EXPECT_EQ(back, values);
}

// The validation layer checks synchronization too (SEMFUSE_VALIDATION=1, as
// under ctest): a buffer cleared and then written by a pass with no barrier
// between them must be reported, since lavapipe, which runs the commands in
// turn, would give the right bytes all the same.
TEST_F(VkSmoke, ValidationReportsAMissingBarrier) {
  if (!ctx().sync_validation_enabled()) GTEST_SKIP() << "no synchronization validation (SEMFUSE_VALIDATION unset?)";
  ComputePipeline pipeline(ctx(), engine::vk_passes::kFillSequence);
  const uint32_t n = 1024;
  Buffer out(ctx(), n * sizeof(float), MemoryUse::Device, "out");
  CommandRecorder rec(ctx());
  const FillPush push{1.0f, 1.0f, 0.0f, n};
  rec.begin();
  rec.fill(out, 0);
  rec.dispatch(pipeline, engine::vk::PassResources().set("Out", out.whole()), push, engine::vk::grid_for(ctx(), n, 64));
  rec.submit_and_wait();
  const std::vector<std::string> messages = ctx().validation_messages();
  const bool reported = std::any_of(messages.begin(), messages.end(), [](const std::string& m) {
    return m.find("SYNC-HAZARD-WRITE-AFTER-WRITE") != std::string::npos;
  });
  EXPECT_TRUE(reported) << messages.size() << " validation messages, none a write-after-write hazard";
  // A command that drew such a report fails, its outputs written or not.
  EXPECT_EQ(host::exit_status_after_validation(ctx(), 0), 1);
  EXPECT_EQ(host::exit_status_after_validation(ctx(), 130), 130);
  ctx().clear_validation_messages();  // the expected ones
  EXPECT_EQ(host::exit_status_after_validation(ctx(), 0), 0);
}

}  // namespace
}  // namespace semfuse::test
