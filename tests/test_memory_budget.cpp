// The memory budget (--max-memory; docs/design.md, "Memory budget"): the
// device's limit refuses an allocation before it is made, the frames in
// flight are counted queue by queue and checked before the first frame is
// decoded, and the CRF's host arrays, then its device buffers, are held to
// what the budget leaves them; each refusal names the part, the budget and
// what to change.
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "engine/crf/dense_crf.h"
#include "engine/fusion/semantic_fusion.h"
#include "engine/vk/buffer.h"
#include "engine/vk/error.h"
#include "host/crf/crf_memory.h"
#include "host/pipeline/frame_memory.h"
#include "host/pipeline/reconstruction.h"
#include "host/runtime/memory_budget.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

constexpr uint64_t kMiB = 1u << 20;

std::string message_of(const std::function<void()>& run) {
  try {
    run();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

// --- the budget itself ------------------------------------------------------

TEST(MemoryBudget, RefusalsNameThePartTheBudgetAndTheRemedy) {
  const host::MemoryBudget budget(10 * kMiB, "--max-memory");
  EXPECT_EQ(budget.describe(), "10.0 MiB (--max-memory)");
  EXPECT_NO_THROW(budget.require("a part", 10 * kMiB, "", "raise it"));
  EXPECT_EQ(message_of([&] { budget.require("the queue", 11 * kMiB, "7 frames", "raise --max-memory"); }),
            "the queue needs 11.0 MiB (7 frames), over the memory budget of 10.0 MiB (--max-memory); "
            "raise --max-memory");
  EXPECT_EQ(message_of([&] { budget.require("the rest", 5 * kMiB, "", 4 * kMiB, "raise --max-memory"); }),
            "the rest needs 5.0 MiB, over the 4.0 MiB the memory budget of 10.0 MiB (--max-memory) leaves it; "
            "raise --max-memory");
  EXPECT_THROW(budget.require("x", 11 * kMiB, "", ""), host::MemoryBudgetError);
}

class DeviceMemory : public GpuTest {};

// On lavapipe device memory is host memory: the default is 3/4 of the
// host's, not of the fixed 2 GiB heap lavapipe reports.
TEST_F(DeviceMemory, TheDefaultBudgetFollowsTheDevice) {
  EXPECT_EQ(host::MemoryBudget::for_device(ctx(), 123 * kMiB).bytes(), 123 * kMiB);
  const uint64_t expected = ctx().is_cpu_device() && host::physical_memory_bytes() > 0
                                ? host::physical_memory_bytes() / 4 * 3
                                : ctx().limits().device_local_heap_bytes / 4 * 3;
  EXPECT_EQ(host::MemoryBudget::for_device(ctx(), 0).bytes(), expected);
  EXPECT_GT(host::physical_memory_bytes(), 0u);
}

TEST_F(DeviceMemory, AllocationsPastTheLimitAreRefusedBeforeTheyAreMade) {
  const VkDeviceSize before = ctx().allocated_bytes();
  {
    const engine::vk::ScopedMemoryLimit limit(ctx(), before + kMiB, "(a test's limit); raise it");
    const engine::vk::Buffer fits(ctx(), kMiB / 2, engine::vk::MemoryUse::Device, "fits");
    const std::string what = message_of(
        [&] { engine::vk::Buffer(ctx(), kMiB, engine::vk::MemoryUse::Device, "too much"); });
    EXPECT_NE(what.find("device memory: buffer 'too much' (1.0 MiB) would take the memory held to"), std::string::npos)
        << what;
    EXPECT_NE(what.find("over the limit of"), std::string::npos) << what;
    EXPECT_NE(what.find("(a test's limit); raise it"), std::string::npos) << what;
    EXPECT_THROW(engine::vk::Buffer(ctx(), kMiB, engine::vk::MemoryUse::Upload, "staging"),
                 engine::vk::MemoryLimitError);
    EXPECT_GE(ctx().allocated_bytes(), before + fits.size());  // the one that fits, nothing of the refused ones
    EXPECT_LE(ctx().allocated_bytes(), before + kMiB);
  }
  // The limit ends with its scope.
  EXPECT_EQ(ctx().memory_limit(), 0u);
  EXPECT_NO_THROW(engine::vk::Buffer(ctx(), 4 * kMiB, engine::vk::MemoryUse::Device, "after"));
}

// --- the frames in flight ---------------------------------------------------

// A scan of the given sizes whose frames must never be decoded.
class SizedScan : public host::ScanSource {
 public:
  SizedScan(uint32_t depth_w, uint32_t depth_h, uint32_t color_w, uint32_t color_h) {
    info_.frame_count = 100;
    info_.depth_width = depth_w;
    info_.depth_height = depth_h;
    info_.color_width = color_w;
    info_.color_height = color_h;
    info_.has_labels = info_.has_instances = true;
  }
  const host::ScanInfo& info() const override { return info_; }
  host::Frame read_frame(size_t) const override {
    ++reads;
    throw std::logic_error("a frame was decoded");
  }
  mutable std::atomic<int> reads{0};

 private:
  host::ScanInfo info_;
};

class StubSegmenter : public host::Segmenter {
 public:
  explicit StubSegmenter(uint64_t pixels) : pixels_(pixels) {}
  std::string describe() const override { return "stub"; }
  host::ClassConfidences segment(const host::Frame&, size_t) override { return {}; }
  uint64_t output_pixels(const host::ScanInfo&) const override { return pixels_; }

 private:
  uint64_t pixels_;
};

TEST(FramesInFlight, EveryQueueIsCounted) {
  SizedScan scan(640, 480, 1296, 968);
  scan.set_read_annotations(false, false);
  const uint64_t depth = 640 * 480, color = 1296 * 968;
  host::ReconstructOptions options;  // 2 decode threads, 4 frames decoded ahead
  host::FramesInFlight f = host::frames_in_flight(scan, options);
  EXPECT_EQ(f.frames, 5u);  // 4 ahead, 1 fused
  EXPECT_EQ(f.decoders, 2u);
  EXPECT_EQ(f.frame_bytes, depth * 6);
  EXPECT_EQ(f.decode_bytes, color * 6 + depth * 2);
  EXPECT_EQ(f.segment_bytes, 0u);
  EXPECT_EQ(f.bytes(), 5 * depth * 6 + 2 * (color * 6 + depth * 2));

  options.decode_threads = 0;  // decoded in turn with fusion: one frame
  f = host::frames_in_flight(scan, options);
  EXPECT_EQ(f.frames, 1u);
  EXPECT_EQ(f.decoders, 1u);
  options.decode_threads = 64;  // threads past the queue's depth wait, holding nothing
  EXPECT_EQ(host::frames_in_flight(scan, options).decoders, 4u);
  options.decode_threads = 2;

  // With semantics: the label images at their pixel budget (4 x the colour
  // image), the segmenter's lookahead and the frame it works on, its
  // confidences at the most pixels it makes, the packed records.
  scan.set_read_annotations(true, false);
  options.semantics = std::make_shared<host::SemanticOptions>();
  options.semantics->segmenter = std::make_unique<StubSegmenter>(4 * color);
  f = host::frames_in_flight(scan, options);
  const uint64_t classes = 20, words = engine::semantic_pixel_words(20);
  EXPECT_EQ(f.frames, 7u);
  EXPECT_EQ(f.frame_bytes, depth * 6 + 4 * color * 2 + depth * words * 4);
  EXPECT_EQ(f.decode_bytes, color * 6 + depth * 2 + 4 * color * 2);
  EXPECT_EQ(f.segment_bytes, 4 * color * (classes * 4 + 24) + depth * classes * 4 + depth * 8);
  scan.set_read_annotations(true, true);
  EXPECT_EQ(host::frames_in_flight(scan, options).frame_bytes, depth * 6 + 2 * 4 * color * 2 + depth * words * 4);
  EXPECT_EQ(f.describe().rfind("7 frames of ", 0), 0u) << f.describe();
}

// A budget too small for the frames in flight stops the run before a frame
// is decoded, naming the queue and how to hold fewer frames.
TEST_F(DeviceMemory, ReconstructionRefusesABudgetBelowItsFramesInFlight) {
  SizedScan scan(640, 480, 640, 480);
  scan.set_read_annotations(false, false);  // as a run without semantics decodes
  host::ReconstructOptions options;
  options.max_memory_bytes = 4 * kMiB;
  host::Reconstruction reconstruction(ctx(), options);
  const std::atomic<bool> stop{false};
  const std::string what = message_of([&] { reconstruction.run(scan, {}, stop); });
  EXPECT_EQ(what.rfind("the queue of frames in flight needs ", 0), 0u) << what;
  EXPECT_NE(what.find("(5 frames of 1.8 MiB, 2 decoders of 2.3 MiB), over the memory budget of 4.0 MiB "
                      "(--max-memory); raise --max-memory, or decode in turn with fusion (--decode-threads 0)"),
            std::string::npos)
      << what;
  EXPECT_EQ(scan.reads.load(), 0);
}

// What the budget leaves beside the frames in flight is the volume's; past
// it the volume says so in the budget's terms.
TEST_F(DeviceMemory, TheVolumeHasWhatTheFramesInFlightLeave) {
  SizedScan scan(64, 48, 64, 48);
  host::ReconstructOptions options;
  options.max_memory_bytes = kMiB;  // the frames fit, the volume's smallest start does not
  host::Reconstruction reconstruction(ctx(), options);
  const std::atomic<bool> stop{false};
  const std::string what = message_of([&] { reconstruction.run(scan, {}, stop); });
  EXPECT_NE(what.find("the sparse volume's smallest start"), std::string::npos) << what;
  EXPECT_NE(what.find("the memory budget of 1.0 MiB (--max-memory) leaves the volume beside"), std::string::npos)
      << what;
  EXPECT_EQ(scan.reads.load(), 0);
}

// --- the CRF ----------------------------------------------------------------

// A flat 60 x 60 grid of vertices, half of them leaning to class 0, half to
// class 1, 4 classes.
engine::TriangleMesh labelled_grid() {
  engine::TriangleMesh m;
  constexpr uint32_t kSide = 60, kClasses = 4;
  m.class_count = kClasses;
  for (uint32_t y = 0; y < kSide; ++y) {
    for (uint32_t x = 0; x < kSide; ++x) {
      m.positions.insert(m.positions.end(), {0.02f * x, 0.02f * y, 0.0f});
      m.normals.insert(m.normals.end(), {0.0f, 0.0f, 1.0f});
      m.colors.insert(m.colors.end(), {uint8_t(100 + x), 90, uint8_t(80 + y)});
      const uint32_t c = x < kSide / 2 ? 0 : 1;
      for (uint32_t k = 0; k < kClasses; ++k) m.class_confidences.push_back(k == c ? 0.7f : 0.1f);
      m.reliability.push_back(0.5f);
    }
  }
  for (uint32_t y = 0; y + 1 < kSide; ++y) {
    for (uint32_t x = 0; x + 1 < kSide; ++x) {
      const uint32_t v = y * kSide + x;
      m.indices.insert(m.indices.end(), {v, v + 1, v + kSide, v + 1, v + kSide + 1, v + kSide});
    }
  }
  return m;
}

TEST_F(DeviceMemory, TheCrfIsHeldToTheBudgetHostArraysFirst) {
  engine::TriangleMesh mesh = labelled_grid();
  const uint64_t n = mesh.vertex_count();
  const uint64_t host_part = host::mesh_bytes(mesh) + engine::crf_host_bytes(n, 4);
  EXPECT_EQ(engine::crf_host_bytes(n, 4), n * (8 * 4 + 80 + 72));
  engine::CrfParams params;

  // Below the mesh and its host arrays: refused before anything is built.
  const std::string host_what = message_of([&] {
    host::CrfMemoryGuard guard(ctx(), host::MemoryBudget(host_part - 1, "--max-memory"), mesh);
  });
  EXPECT_EQ(host_what.rfind("the CRF on 3600 vertices needs ", 0), 0u) << host_what;
  EXPECT_NE(host_what.find("at 4 classes; its device buffers come on top), over the memory budget of"),
            std::string::npos)
      << host_what;
  EXPECT_NE(host_what.find("raise --max-memory, or refine a smaller mesh"), std::string::npos) << host_what;

  // Room for the host arrays and a few KiB: a device buffer is refused.
  const std::vector<float> before = mesh.class_confidences;
  {
    const host::CrfMemoryGuard guard(ctx(), host::MemoryBudget(ctx().allocated_bytes() + host_part + 4096,
                                                               "--max-memory"),
                                     mesh);
    const std::string device_what = message_of([&] { engine::DenseCrf(ctx()).refine(mesh, params); });
    EXPECT_EQ(device_what.rfind("device memory: buffer '", 0), 0u) << device_what;
    EXPECT_NE(device_what.find("leaves the CRF's device buffers beside the mesh and its host arrays); raise "
                               "--max-memory"),
              std::string::npos)
        << device_what;
  }
  EXPECT_EQ(mesh.class_confidences, before);  // a refused CRF leaves the mesh as it was
  EXPECT_EQ(ctx().memory_limit(), 0u);

  // With room, it runs within the limit: the device's peak stays under it.
  engine::TriangleMesh reference = labelled_grid();
  engine::DenseCrf(ctx()).refine(reference, params);
  {
    const host::CrfMemoryGuard guard(ctx(), host::MemoryBudget(ctx().allocated_bytes() + host_part + 64 * kMiB,
                                                               "--max-memory"),
                                     mesh);
    engine::DenseCrf crf(ctx());
    EXPECT_NO_THROW(crf.refine(mesh, params));
  }
  EXPECT_EQ(mesh.class_confidences, reference.class_confidences);
}

}  // namespace
}  // namespace semfuse::test
