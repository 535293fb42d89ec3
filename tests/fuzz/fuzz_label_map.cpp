// ScanNet's label map, scannetv2-labels.combined.tsv
// (host/scan/scannet_label_map.h). What it reads must look up again: each
// entry's id and raw category map to the entry's nyu40 id.
#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/scan/scannet_label_map.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.tsv", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    const host::ScanNetLabelMap map = host::read_scannet_label_map(path);
    for (const host::LabelMapEntry& e : map.entries()) {
      if (e.nyu40id > 40) fuzz::finding("an nyu40 id above 40 was accepted");
      if (map.nyu40_of_label_id(e.id) != e.nyu40id || map.nyu40_of_raw_category(e.raw_category) != e.nyu40id) {
        fuzz::finding("entry " + std::to_string(e.id) + " does not look up to its own nyu40 id");
      }
    }
  });
  return 0;
}
