#include "host/io/npy_writer.h"

#include <bit>
#include <stdexcept>
#include <vector>

#include "host/runtime/atomic_file.h"

namespace semfuse::host {

const char* npy_float_name(NpyFloat type) { return type == NpyFloat::float16 ? "float16" : "float32"; }

std::string npy_header(size_t rows, size_t cols, NpyFloat type) {
  std::string dict = std::string("{'descr': '") + (type == NpyFloat::float16 ? "<f2" : "<f4") +
                     "', 'fortran_order': False, 'shape': (" + std::to_string(rows) + ", " + std::to_string(cols) +
                     "), }";
  // numpy aligns the data to 64 bytes: pad the dict with spaces, end with '\n'.
  constexpr size_t kPreamble = 10, kAlign = 64;
  size_t total = kPreamble + dict.size() + 1;
  total = (total + kAlign - 1) / kAlign * kAlign;
  dict.append(total - kPreamble - dict.size() - 1, ' ');
  dict += '\n';
  if (dict.size() > 65535) throw std::invalid_argument("npy header too long for format 1.0");
  std::string out = "\x93NUMPY";
  out += static_cast<char>(1);  // major version
  out += static_cast<char>(0);  // minor version
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict;
}

uint16_t float_to_half(float value) {
  const uint32_t f = std::bit_cast<uint32_t>(value);
  const uint16_t sign = static_cast<uint16_t>((f >> 16) & 0x8000u);
  const uint32_t exponent = (f >> 23) & 0xffu;
  const uint32_t mantissa = f & 0x7fffffu;
  if (exponent == 0xff) return sign | (mantissa ? 0x7e00u : 0x7c00u);  // NaN (quiet), infinity
  // The value as an unbiased exponent e and a 24-bit significand.
  const int e = static_cast<int>(exponent) - 127;
  if (e > 15) return sign | 0x7c00u;  // beyond the largest half: infinity
  const uint32_t significand = mantissa | 0x800000u;
  // Half keeps 11 significant bits for normals (e >= -14); below that the
  // subnormal spacing 2^-24 fixes how many bits survive. `shift` drops the
  // rest, rounding to nearest, ties to even.
  const int shift = e >= -14 ? 13 : 13 + (-14 - e);
  // Float subnormals and anything below 2^-25, half the smallest half
  // subnormal, round to zero (2^-25 itself is a tie, and it goes to zero,
  // the even neighbour, in the arithmetic below).
  if (exponent == 0 || shift > 25) return sign;
  uint32_t kept = significand >> shift;
  const uint32_t rest = significand & ((1u << shift) - 1u);
  const uint32_t half_way = 1u << (shift - 1);
  if (rest > half_way || (rest == half_way && (kept & 1u))) ++kept;
  if (e >= -14) {
    // kept is 1.mmmmmmmmmm (11 bits); rounding may carry into the exponent.
    uint32_t biased = static_cast<uint32_t>(e + 15);
    if (kept == 0x800u) {
      kept >>= 1;
      ++biased;
    }
    if (biased >= 31) return sign | 0x7c00u;
    return static_cast<uint16_t>(sign | (biased << 10) | (kept & 0x3ffu));
  }
  // Subnormal half: kept is the mantissa; a carry to 0x400 is the smallest
  // normal, which the same bit pattern already encodes.
  return static_cast<uint16_t>(sign | kept);
}

void write_npy(const std::filesystem::path& path, std::span<const float> values, size_t rows, size_t cols,
               NpyFloat type) {
  if (values.size() != rows * cols) {
    throw std::invalid_argument(path.string() + ": " + std::to_string(values.size()) + " values for a " +
                                std::to_string(rows) + " x " + std::to_string(cols) + " array");
  }
  static_assert(std::endian::native == std::endian::little, ".npy data is written as little endian");
  AtomicFile file(path);
  const std::string header = npy_header(rows, cols, type);
  file.stream().write(header.data(), static_cast<std::streamsize>(header.size()));
  if (type == NpyFloat::float32) {
    file.stream().write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * 4));
  } else {
    // In slices, so a scan-sized array is never held twice.
    constexpr size_t kSlice = 1 << 16;
    std::vector<uint16_t> half;
    for (size_t start = 0; start < values.size(); start += kSlice) {
      const size_t n = std::min(kSlice, values.size() - start);
      half.resize(n);
      for (size_t i = 0; i < n; ++i) half[i] = float_to_half(values[start + i]);
      file.stream().write(reinterpret_cast<const char*>(half.data()), static_cast<std::streamsize>(n * 2));
    }
  }
  file.commit();
}

}  // namespace semfuse::host
