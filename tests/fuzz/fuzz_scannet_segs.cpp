// ScanNet's over-segmentation, <scene>_vh_clean_2.0.010000.segs.json
// (host/scan/scannet_annotations.h).
#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_annotations.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.segs.json", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] { (void)host::read_scannet_segs_json(path); });
  return 0;
}
