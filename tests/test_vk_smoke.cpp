// The compute layer end to end: pipeline from embedded SPIR-V, push
// constants, a dispatch, a readback and timestamps; and that lavapipe's
// plain float ops round like the CPU's (the CPU references depend on it).
#include <gtest/gtest.h>

#include <vector>

#include "engine/vk/buffer.h"
#include "engine/vk/commands.h"
#include "engine/vk/pipeline.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

using engine::vk::Buffer;
using engine::vk::CommandRecorder;
using engine::vk::ComputePipeline;
using engine::vk::MemoryUse;

struct FillPush {
  float a, b, c;
  uint32_t n;
};

class VkSmoke : public GpuTest {};

TEST_F(VkSmoke, DispatchWritesBitExactFloats) {
  ComputePipeline pipeline(ctx(), {"vk/fill_sequence", engine::vk::storage_bindings(1), sizeof(FillPush), {}});
  const uint32_t n = 100000;
  Buffer out(ctx(), n * sizeof(float), MemoryUse::Device, "out");
  CommandRecorder rec(ctx());
  FillPush push{0.7311f, 3.1f, -0.123f, n};
  rec.begin();
  rec.mark("fill");
  rec.dispatch(pipeline, {out.whole()}, push, engine::vk::grid_for(ctx(), n, 64));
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

}  // namespace
}  // namespace semfuse::test
