// Zip archives (host/scan/zip_archive.h): the central directory at open,
// then the first members' bytes, inflated and CRC-checked.
#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/scan/zip_archive.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = fuzz::write_input("input.zip", data, size);
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    const host::ZipArchive zip(path);
    size_t read = 0;
    for (const std::string& name : zip.names()) {
      if (read++ == 4) break;
      fuzz::expect_clean<host::ScanError>(path.string(), [&] { (void)zip.read(name); });
    }
  });
  return 0;
}
