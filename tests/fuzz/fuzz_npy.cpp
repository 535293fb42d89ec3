// NumPy .npy files (host/segmenters/npy_file.h), both ways in: parse_npy on
// the bytes in memory and read_npy on the same bytes as a file, which reads
// the header first and the data straight into place. They must agree.
#include <cstring>

#include "fuzz_support.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/npy_file.h"

using namespace semfuse;

namespace {

void check_shape(const host::NpyArray& a) {
  uint64_t count = 1;
  for (uint64_t d : a.shape) count *= d;
  if (count != a.values.size()) fuzz::finding("the values do not fill the shape");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  const auto path = fuzz::write_input("input.npy", data, size);
  bool parsed = false, read = false;
  host::NpyArray from_memory, from_file;
  fuzz::expect_clean<host::ScanError>("input.npy", [&] {
    from_memory = host::parse_npy(bytes, "input.npy");
    check_shape(from_memory);
    parsed = true;
  });
  fuzz::expect_clean<host::ScanError>(path.string(), [&] {
    from_file = host::read_npy(path);
    check_shape(from_file);
    read = true;
  });
  if (parsed != read) {
    fuzz::finding(parsed ? "parse_npy accepts what read_npy refuses" : "read_npy accepts what parse_npy refuses");
  }
  if (parsed && (from_memory.descr != from_file.descr || from_memory.shape != from_file.shape ||
                 from_memory.values.size() != from_file.values.size() ||
                 std::memcmp(from_memory.values.data(), from_file.values.data(), from_file.values.size() * 4) != 0)) {
    fuzz::finding("parse_npy and read_npy read different arrays");
  }
  return 0;
}
