#pragma once
// NumPy .npy files (format versions 1.0, 2.0 and 3.0), as np.save writes
// them: the magic string, a header that is a Python dict literal
// ({'descr': '<f4', 'fortran_order': False, 'shape': (20, 480, 640), }),
// then the array's bytes. semfuse reads little-endian floating-point arrays
// in C order, which is what a user's network output saved with np.save is;
// anything else is refused with a message saying what the file holds.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace semfuse::host {

struct NpyArray {
  std::string descr;            // the dtype as the header spells it, e.g. "<f2"
  std::vector<uint64_t> shape;  // C order: the last axis varies fastest
  std::vector<float> values;    // every element, converted to float32, C order
};

// Reads a float16, float32 or float64 array. Throws ScanError naming the
// file and what is wrong: not an .npy file, an unsupported version, a
// malformed header, another dtype, big-endian or Fortran-order data, or a
// data size that does not match the shape.
NpyArray read_npy(const std::filesystem::path& path);

// Parses an .npy file held in memory; `name` stands for it in errors.
NpyArray parse_npy(const std::vector<uint8_t>& bytes, const std::string& name);

// IEEE 754 binary16 to float32, exactly (subnormals, infinities and NaN too).
float half_to_float(uint16_t half);

}  // namespace semfuse::host
