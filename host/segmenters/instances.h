#pragma once
// Object instances a 2D instance segmenter (Mask R-CNN and alike) found in
// one frame, at the colour image's resolution: what the instance-mapping
// stage (seed 003: 3D IoU association, label counts) takes, beside the
// per-pixel confidences the same detections give the semantic fusion.

#include <array>
#include <cstdint>
#include <vector>

namespace semfuse::host {

struct DetectedInstance {
  uint16_t class_id = 0;       // ClassSet id (nyu40 for the built-in sets)
  uint32_t class_index = 0;    // its index in the run's ClassSet
  float score = 0.0f;          // the detector's confidence, 0..1
  std::array<float, 4> box{};  // x0, y0, x1, y1 in image pixels
  std::vector<uint8_t> mask;   // width x height, 1 inside the instance
  uint32_t pixels = 0;         // how many mask pixels are set
};

struct FrameInstances {
  uint32_t width = 0, height = 0;
  std::vector<DetectedInstance> instances;  // in the detector's order (by score)
};

}  // namespace semfuse::host
