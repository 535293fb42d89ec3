#pragma once
// Bilinear resizing of pixel-major multi-channel float images (class
// confidences: values[(v * width + u) * channels + c]), with pixel centres
// at half-integers as cv::INTER_LINEAR places them. OpenCV's generic path
// for 20+ channels is several times slower than this separable loop, and
// the ONNX segmenter resizes every frame's confidences to the colour image
// (tens of megabytes) with it.

#include <cstddef>

namespace semfuse::host {

// Writes all dst_width x dst_height x channels values of `dst`.
void resize_confidences_bilinear(const float* src, size_t src_width, size_t src_height, float* dst,
                                 size_t dst_width, size_t dst_height, size_t channels);

}  // namespace semfuse::host
