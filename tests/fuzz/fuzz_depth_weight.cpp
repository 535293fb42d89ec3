// W^D files (host/semantics/depth_weight_file.h), as `reconstruct
// --depth-weight FILE.json` reads them: what it accepts must weigh every
// depth with a number in [0, 1].
#include <cmath>

#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/semantics/depth_weight_file.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = fuzz::write_input("weight.json", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    const host::DepthWeightFile file = host::read_depth_weight_file(path);
    for (double d : {0.0, file.curve.depth_lo, 1.0, 2.5, file.curve.depth_hi, 50.0}) {
      const double w = file.curve.at(d);
      if (!(w >= 0.0 && w <= 1.0)) fuzz::finding("an accepted W^D file weighs a depth outside [0, 1]");
    }
  });
  return 0;
}
