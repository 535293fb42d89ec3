// ScanNet's <scene>.aggregation.json (host/scan/scannet_annotations.h),
// then composed into per-vertex labels and instances over a segmentation
// that holds most of the segments it names (every one whose id is not 3
// modulo 7, so that the composition's own refusal runs too).
#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_annotations.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.aggregation.json", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    const host::ScanNetAggregation aggregation = host::read_scannet_aggregation_json(path);
    host::ScanNetSegmentation segmentation;
    for (const host::ScanNetSegGroup& g : aggregation.seg_groups) {
      for (uint32_t s : g.segments) {
        if (s % 7 != 3 && segmentation.seg_indices.size() < 100000) segmentation.seg_indices.push_back(s);
      }
    }
    host::AnnotationSources sources;
    sources.aggregation = path.string();
    const host::VertexAnnotations a = host::compose_vertex_annotations(aggregation, segmentation, nullptr, sources);
    if (a.instances.size() != segmentation.seg_indices.size()) fuzz::finding("instances are not one per vertex");
  });
  return 0;
}
