// Annotations finer than depth are sampled at the depth pixels before a
// segmenter works on them (host/segmenters/annotations_at_depth.h): the
// ground-truth source's confidences at depth are then exactly those of its
// full-size one-hot image mapped to depth, and coarser annotations are
// used as they are.
#include <gtest/gtest.h>

#include "host/scan/scannet_label_map.h"
#include "host/segmenters/annotations_at_depth.h"
#include "host/segmenters/ground_truth_segmenter.h"
#include "host/segmenters/simulated_segmenter.h"
#include "host/semantics/class_set.h"

namespace semfuse::test {
namespace {

using host::Frame;

Frame frame_with_labels(uint32_t lw, uint32_t lh, uint32_t dw, uint32_t dh) {
  Frame f;
  f.width = dw;
  f.height = dh;
  f.depth.assign(size_t(dw) * dh, 1500);
  f.label_width = lw;
  f.label_height = lh;
  for (uint32_t i = 0; i < lw * lh; ++i) {
    f.labels.push_back(uint16_t(1 + (i * 7 + i / lw) % 5));  // nyu40 ids 1..5
    f.instances.push_back(uint16_t(i % 3));
  }
  return f;
}

host::ScanNetLabelMap identity_map() {
  std::vector<host::LabelMapEntry> entries;
  for (uint32_t id = 1; id <= 40; ++id) {
    host::LabelMapEntry e;
    e.id = id;
    e.raw_category = e.category = "c" + std::to_string(id);
    e.nyu40id = id;
    entries.push_back(e);
  }
  return host::ScanNetLabelMap(std::move(entries));
}

TEST(AnnotationsAtDepth, FinerAnnotationsAreSampledAtTheDepthPixels) {
  const Frame f = frame_with_labels(13, 9, 6, 4);
  const host::AnnotationsAtDepth at(f);
  EXPECT_EQ(at.width(), 6u);
  EXPECT_EQ(at.height(), 4u);
  const std::vector<uint32_t> cols = host::nearest_samples(6, 13), rows = host::nearest_samples(4, 9);
  for (uint32_t v = 0; v < 4; ++v) {
    for (uint32_t u = 0; u < 6; ++u) {
      EXPECT_EQ(at.labels()[v * 6 + u], f.labels[rows[v] * 13 + cols[u]]);
      EXPECT_EQ(at.instances()[v * 6 + u], f.instances[rows[v] * 13 + cols[u]]);
    }
  }
  const Frame coarse = frame_with_labels(3, 2, 6, 4);
  const host::AnnotationsAtDepth same(coarse);
  EXPECT_EQ(same.width(), 3u);
  EXPECT_EQ(same.labels().data(), coarse.labels.data());  // a view, no copy
}

TEST(AnnotationsAtDepth, GroundTruthAtDepthIsTheFullSizeOneHotMapped) {
  const host::ScanNetLabelMap map = identity_map();
  host::GroundTruthSegmenter truth(map, host::ClassSet::scannet20());
  const Frame f = frame_with_labels(26, 18, 12, 8);
  const host::ClassConfidences got = truth.segment(f, 0);
  EXPECT_EQ(got.width, 12u);
  EXPECT_EQ(got.height, 8u);
  // The same labels at depth size from the start give the one-hot image
  // that mapping the full-size one would.
  Frame small = f;
  const host::AnnotationsAtDepth at(f);
  small.labels.assign(at.labels().begin(), at.labels().end());
  small.label_width = 12;
  small.label_height = 8;
  small.instances.clear();
  EXPECT_EQ(truth.segment(small, 0).values, got.values);
}

TEST(AnnotationsAtDepth, SimulatedSourceWorksAtDepthSize) {
  const host::ScanNetLabelMap map = identity_map();
  host::SimulatedSegmenter simulated(map, host::ClassSet::scannet20());
  const host::ClassConfidences got = simulated.segment(frame_with_labels(130, 90, 64, 48), 0);
  EXPECT_EQ(got.width, 64u);
  EXPECT_EQ(got.height, 48u);
  host::ScanInfo scan;
  scan.depth_width = 640;
  scan.depth_height = 480;
  scan.color_width = 1296;
  scan.color_height = 968;
  EXPECT_EQ(simulated.output_pixels(scan), 640u * 480u);
}

}  // namespace
}  // namespace semfuse::test
