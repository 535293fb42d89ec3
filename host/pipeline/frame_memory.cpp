#include "host/pipeline/frame_memory.h"

#include <algorithm>

#include "engine/fusion/semantic_fusion.h"
#include "engine/vk/error.h"
#include "host/scan/pixel_budget.h"

namespace semfuse::host {

std::string FramesInFlight::describe() const {
  std::string text = std::to_string(frames) + " frames of " + engine::vk::mib_text(frame_bytes) + ", " +
                     std::to_string(decoders) + (decoders == 1 ? " decoder of " : " decoders of ") +
                     engine::vk::mib_text(decode_bytes);
  if (segment_bytes > 0) text += ", segmentation " + engine::vk::mib_text(segment_bytes);
  return text;
}

FramesInFlight frames_in_flight(const ScanSource& source, const ReconstructOptions& options) {
  const ScanInfo& scan = source.info();
  const SemanticOptions* sem = options.semantics.get();
  const uint64_t depth_pixels = uint64_t(scan.depth_width) * scan.depth_height;
  const uint64_t color_pixels = uint64_t(scan.color_width) * scan.color_height;
  const uint64_t annotation_pixels = PixelBudget::for_annotations(scan).pixels();
  const int annotation_kinds = int(source.reads_labels() && scan.has_labels) + int(source.reads_instances() && scan.has_instances);

  FramesInFlight f;
  // FramePrefetcher: `prefetch_depth` frames decoded or being decoded ahead
  // when it has workers. SegmenterPrefetcher: `lookahead` segmented frames
  // waiting and the one its worker segments. The frame being fused.
  const size_t prefetched = options.decode_threads > 0 ? std::max<size_t>(1, options.prefetch_depth) : 0;
  const size_t segmenting = sem ? sem->lookahead + (sem->lookahead > 0 ? 1 : 0) : 0;
  f.frames = prefetched + segmenting + 1;
  const uint32_t classes = sem ? static_cast<uint32_t>(sem->classes.size()) : 0;
  // Depth (uint16) and colour registered to it (RGBA8); the annotation
  // images widened to uint16; the packed records semantic fusion uploads.
  f.frame_bytes = depth_pixels * (2 + 4) + annotation_kinds * annotation_pixels * 2 +
                  (sem ? depth_pixels * engine::semantic_pixel_words(classes) * 4 : 0);
  f.decoders = options.decode_threads > 0 ? std::min<size_t>(options.decode_threads, prefetched) : 1;
  // The colour image decoded (BGR) and converted (RGB), the depth image
  // inflated, one annotation image decoded before it is widened.
  f.decode_bytes = color_pixels * 6 + depth_pixels * 2 + (annotation_kinds > 0 ? annotation_pixels * 2 : 0);
  if (sem) {
    // The confidences (float per class), their copy at depth resolution
    // when that differs, the reliability weights (two floats a depth
    // pixel) and the segmenter's own per-pixel state (class ids, depth at
    // its pixels, noise fields: 24 bytes a pixel covers the simulated one).
    const uint64_t output_pixels = std::max<uint64_t>(sem->segmenter ? sem->segmenter->output_pixels(scan) : 0, depth_pixels);
    f.segment_bytes = output_pixels * (uint64_t(classes) * 4 + 24) +
                      (output_pixels != depth_pixels ? depth_pixels * classes * 4 : 0) + depth_pixels * 8;
  }
  return f;
}

}  // namespace semfuse::host
