// ScanNet .sens files (host/scan/sens_file.h): the header, the frame table
// and the first frames' colour and depth, decoded as a scan source would:
// at full size, and JPEG colour also reduced by 2 (libjpeg's DCT scaling).
#include <algorithm>

#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/scan/sens_file.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.sens", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    const host::SensReader reader(path);
    const host::SensHeader& h = reader.header();
    for (size_t i = 0; i < std::min<size_t>(reader.frame_count(), 3); ++i) {
      const host::SensImages images = reader.read_frame(i);
      if (images.rgb.size() != size_t(h.color_width) * h.color_height * 3 ||
          images.depth.size() != size_t(h.depth_width) * h.depth_height) {
        fuzz::finding("frame " + std::to_string(i) + " decoded to images of another size than the header's");
      }
      if (h.color_compression == host::SensColorCompression::jpeg) {
        const host::SensImages reduced = reader.read_frame(i, 2);
        const auto [w, h2] = host::reduced_color_size(h.color_width, h.color_height, 2);
        if (reduced.rgb_width != w || reduced.rgb_height != h2 || reduced.rgb.size() != size_t(w) * h2 * 3) {
          fuzz::finding("frame " + std::to_string(i) + " reduced by 2 decoded to another size than " +
                        std::to_string(w) + "x" + std::to_string(h2));
        }
      }
    }
  });
  return 0;
}
