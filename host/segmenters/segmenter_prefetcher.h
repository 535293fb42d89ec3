#pragma once
// Runs the segmenter one frame ahead of the fusion: a worker thread takes
// frames in order from a frame supplier (typically FramePrefetcher), segments
// them and queues the results, at most `depth` ready and waiting, while the
// caller fuses the frame before. So segmentation costs the run nothing as
// long as it is faster than fusion. An error reaches the caller at the frame
// it happened on, after every frame before it, and the worker stops there:
// a segmenter's error as a ScanError naming the segmenter and the frame, the
// supplier's (the scan's own, naming their file and frame) unchanged. With
// depth 0 there is no thread: next() segments in the caller (for timing, or
// for debugging a source). An optional finisher runs on the worker right
// after each segmentation: work on the result that should stay off the
// fusion thread too (the reconstruction turns the confidences into the
// fusion's packed per-pixel input there).

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "host/scan/frame_prefetcher.h"
#include "host/segmenters/segmenter.h"

namespace semfuse::host {

// A frame and its position in the scan (what Segmenter::segment takes).
struct PositionedFrame {
  Frame frame;
  size_t position = 0;
};

struct SegmentedFrame {
  Frame frame;
  size_t position = 0;
  ClassConfidences confidences;  // at the source's resolution (confidences_at_depth maps them)
  double segment_ms = 0.0;       // time Segmenter::segment took
  double frame_wait_ms = 0.0;    // time the worker waited for the supplier
  double finish_ms = 0.0;        // time the finisher took (0 without one)
  // What a finisher made of the confidences for the next stage, when it
  // makes something (the reconstruction: the semantic fusion's packed
  // pixel records, engine::quantize_semantic_pixels).
  std::vector<uint32_t> packed;
  SegmentDetails details;        // the segmenter's own timings and instances (take_details)
};

struct SegmenterTimings {
  size_t frames = 0;
  double segment_ms = 0.0;  // summed over frames
  double wait_ms = 0.0;     // summed time the caller waited in next()
};

class SegmenterPrefetcher {
 public:
  // Returns the next frame in scan order, or nothing at the end. Called on
  // the worker thread only (the caller's thread with depth 0).
  using FrameSupplier = std::function<std::optional<PositionedFrame>()>;
  // Runs on the worker after segment(), on the frame it produced; an
  // exception is that frame's error.
  using Finisher = std::function<void(SegmentedFrame&)>;

  SegmenterPrefetcher(Segmenter& segmenter, FrameSupplier supplier, size_t depth = 1, Finisher finisher = {});
  // Frames from `frames`, whose frames are those at `positions`, in order.
  SegmenterPrefetcher(Segmenter& segmenter, FramePrefetcher& frames, std::vector<size_t> positions,
                      size_t depth = 1, Finisher finisher = {});
  ~SegmenterPrefetcher();
  SegmenterPrefetcher(const SegmenterPrefetcher&) = delete;
  SegmenterPrefetcher& operator=(const SegmenterPrefetcher&) = delete;

  // The next segmented frame, or nothing at the end. Sets *wait_ms to how
  // long the caller waited for it (with depth 0: the whole decode and
  // segmentation). Rethrows a frame's error at that frame.
  std::optional<SegmentedFrame> next(double* wait_ms = nullptr);

  SegmenterTimings timings() const;

 private:
  // One queued result: a frame, the end, or an error.
  struct Item {
    std::optional<SegmentedFrame> frame;
    std::exception_ptr error;
  };
  Item produce();
  void work();

  Segmenter& segmenter_;
  FrameSupplier supplier_;
  size_t depth_;
  Finisher finisher_;
  mutable std::mutex mutex_;
  std::condition_variable ready_, room_;
  std::deque<Item> queue_;
  bool stopping_ = false;
  bool finished_ = false;  // the end or an error was handed out
  SegmenterTimings timings_;
  std::thread worker_;
};

}  // namespace semfuse::host
