#pragma once
// NumPy .npy files (format version 1.0) of a 2-D float array, written
// without numpy: a 10-byte preamble (magic "\x93NUMPY", version 1.0, header
// length), a Python-literal header {'descr': '<f4' or '<f2', 'fortran_order':
// False, 'shape': (rows, cols), } padded with spaces to end in '\n' so the
// data starts on a 64-byte boundary, then the values row after row (C order),
// little endian. numpy.load reads it; so does any .npy reader.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

namespace semfuse::host {

enum class NpyFloat { float32, float16 };
const char* npy_float_name(NpyFloat type);  // "float32", "float16"

// The bytes before the data of a rows x cols array of `type`.
std::string npy_header(size_t rows, size_t cols, NpyFloat type);

// values.size() must be rows * cols (throws std::invalid_argument otherwise).
// float16 rounds each value to nearest, ties to even. Written to a temporary
// name and renamed when complete.
void write_npy(const std::filesystem::path& path, std::span<const float> values, size_t rows, size_t cols,
               NpyFloat type);

// IEEE 754 binary16 bits of `value`, rounded to nearest, ties to even;
// out-of-range values become infinity, NaN stays NaN.
uint16_t float_to_half(float value);

}  // namespace semfuse::host
