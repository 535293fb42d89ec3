#include "host/segmenters/segmenter_prefetcher.h"

#include "engine/util/stopwatch.h"

namespace semfuse::host {

SegmenterPrefetcher::SegmenterPrefetcher(Segmenter& segmenter, FrameSupplier supplier, size_t depth,
                                         Finisher finisher)
    : segmenter_(segmenter), supplier_(std::move(supplier)), depth_(depth), finisher_(std::move(finisher)) {
  if (depth_ > 0) worker_ = std::thread([this] { work(); });
}

SegmenterPrefetcher::SegmenterPrefetcher(Segmenter& segmenter, FramePrefetcher& frames, std::vector<size_t> positions,
                                         size_t depth, Finisher finisher)
    : SegmenterPrefetcher(
          segmenter,
          [&frames, positions = std::move(positions), k = size_t{0}]() mutable -> std::optional<PositionedFrame> {
            std::optional<Frame> f = frames.next();
            if (!f) return std::nullopt;
            // FramePrefetcher hands frames out in the order of `positions`.
            const size_t position = k < positions.size() ? positions[k] : k;
            ++k;
            return PositionedFrame{std::move(*f), position};
          },
          depth, std::move(finisher)) {}

SegmenterPrefetcher::~SegmenterPrefetcher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  room_.notify_all();
  if (worker_.joinable()) worker_.join();
}

SegmenterPrefetcher::Item SegmenterPrefetcher::produce() {
  std::optional<PositionedFrame> in;
  const engine::Stopwatch wait_clock;
  try {
    in = supplier_();
  } catch (...) {
    // The scan's own error (it names the file and frame): passed on as is.
    return Item{std::nullopt, std::current_exception()};
  }
  const double frame_wait_ms = wait_clock.elapsed_ms();
  if (!in) return Item{};
  try {
    const engine::Stopwatch segment_clock;
    ClassConfidences confidences = segmenter_.segment(in->frame, in->position);
    SegmentedFrame out{std::move(in->frame), in->position, std::move(confidences), segment_clock.elapsed_ms(),
                       frame_wait_ms};
    out.details = segmenter_.take_details();  // on segment()'s thread, right after it
    if (finisher_) {
      const engine::ScopedTimer finish_timer(out.finish_ms, engine::ScopedTimer::Mode::store);
      finisher_(out);
    }
    return Item{std::move(out), nullptr};
  } catch (const std::exception& e) {
    return Item{std::nullopt, std::make_exception_ptr(ScanError(
                                  segmenter_.describe() + ", frame " + std::to_string(in->frame.index) +
                                  " (position " + std::to_string(in->position) + "): " + e.what()))};
  } catch (...) {
    return Item{std::nullopt, std::current_exception()};
  }
}

void SegmenterPrefetcher::work() {
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      room_.wait(lock, [&] { return stopping_ || queue_.size() < depth_; });
      if (stopping_) return;
    }
    Item item = produce();
    const bool last = !item.frame;  // the end, or an error: nothing follows
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(item));
    }
    ready_.notify_all();
    if (last) return;
  }
}

std::optional<SegmentedFrame> SegmenterPrefetcher::next(double* wait_ms) {
  const engine::Stopwatch clock;
  Item item;
  if (depth_ == 0) {
    if (finished_) return std::nullopt;
    item = produce();
  } else {
    std::unique_lock<std::mutex> lock(mutex_);
    if (finished_) return std::nullopt;
    ready_.wait(lock, [&] { return !queue_.empty(); });
    item = std::move(queue_.front());
    queue_.pop_front();
  }
  room_.notify_all();
  const double waited = clock.elapsed_ms();
  if (wait_ms) *wait_ms = waited;
  std::lock_guard<std::mutex> lock(mutex_);
  timings_.wait_ms += waited;
  if (!item.frame) {
    finished_ = true;
    if (item.error) std::rethrow_exception(item.error);
    return std::nullopt;
  }
  ++timings_.frames;
  timings_.segment_ms += item.frame->segment_ms;
  return std::move(item.frame);
}

SegmenterTimings SegmenterPrefetcher::timings() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return timings_;
}

}  // namespace semfuse::host
