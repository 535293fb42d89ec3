#pragma once
// What the frames a reconstruction holds at once cost in host memory:
// those decoded ahead (FramePrefetcher), the segmenter's lookahead
// (SegmenterPrefetcher) and the one being fused, with the scratch of the
// decoders and of the one segmentation at work. Estimated from the scan's
// image sizes before the first frame is decoded, so that a budget too
// small for them stops the run before it starts (docs/design.md, "Memory
// budget"). An upper estimate where a frame's own sizes are not known yet:
// annotation images at their pixel budget, a segmenter's confidences at the
// most pixels it makes.

#include <cstddef>
#include <cstdint>
#include <string>

#include "host/pipeline/reconstruction.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {

struct FramesInFlight {
  size_t frames = 0;           // decoded frames held at once, at most
  uint64_t frame_bytes = 0;    // one of them: depth, colour, annotations, the fusion's packed semantic input
  size_t decoders = 0;         // frames being decoded at once
  uint64_t decode_bytes = 0;   // one decoder's scratch: the colour image, depth, an annotation image
  uint64_t segment_bytes = 0;  // one segmentation's: its confidences, at depth too, and its own per-pixel state

  uint64_t bytes() const { return frames * frame_bytes + decoders * decode_bytes + segment_bytes; }
  // "7 frames of 11.7 MiB, 2 decoders of 4.3 MiB, segmentation 143.2 MiB".
  std::string describe() const;
};

// For `source` (its sizes and the annotations it decodes) under `options`
// (decode threads, prefetch depth, the segmenter and its lookahead).
FramesInFlight frames_in_flight(const ScanSource& source, const ReconstructOptions& options);

}  // namespace semfuse::host
