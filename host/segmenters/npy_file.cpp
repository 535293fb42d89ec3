#include "host/segmenters/npy_file.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <variant>

#include "host/scan/scan_source.h"

namespace semfuse::host {

static_assert(std::endian::native == std::endian::little, "the .npy reader assumes a little-endian host");

float half_to_float(uint16_t half) {
  const uint32_t sign = static_cast<uint32_t>(half & 0x8000u) << 16;
  const uint32_t exponent = (half >> 10) & 0x1fu;
  uint32_t mantissa = half & 0x3ffu;
  uint32_t bits;
  if (exponent == 0x1f) {
    bits = sign | 0x7f800000u | (mantissa << 13);  // infinity or NaN (payload kept)
  } else if (exponent != 0) {
    bits = sign | ((exponent + 112u) << 23) | (mantissa << 13);  // rebias 15 -> 127
  } else if (mantissa == 0) {
    bits = sign;  // signed zero
  } else {
    // Subnormal half: normalise, since every half subnormal is a normal float.
    int e = 113;
    while ((mantissa & 0x400u) == 0) {
      mantissa <<= 1;
      --e;
    }
    bits = sign | (static_cast<uint32_t>(e) << 23) | ((mantissa & 0x3ffu) << 13);
  }
  return std::bit_cast<float>(bits);
}

namespace {

// A value of the header dict: a string, a bool, or a tuple of integers.
using HeaderValue = std::variant<std::string, bool, std::vector<uint64_t>>;

// Recursive descent over the small subset of Python literal syntax that
// np.save writes; anything else is a malformed header.
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& name) : s_(text), name_(name) {}

  std::map<std::string, HeaderValue> dict() {
    std::map<std::string, HeaderValue> d;
    expect('{');
    for (;;) {
      skip_space();
      if (peek() == '}') break;
      std::string key = string_literal();
      expect(':');
      HeaderValue value = value_literal();
      if (!d.emplace(key, std::move(value)).second) fail("the key '" + key + "' appears twice");
      skip_space();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      if (peek() != '}') fail("expected ',' or '}'");
    }
    ++i_;
    skip_space();
    if (i_ != s_.size()) fail("text after the dict");
    return d;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw ScanError(name_ + ": malformed .npy header (" + what + " at character " + std::to_string(i_) +
                    "): " + s_);
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void skip_space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  void expect(char c) {
    skip_space();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  std::string string_literal() {
    skip_space();
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a string");
    const size_t end = s_.find(quote, i_ + 1);
    if (end == std::string::npos) fail("unterminated string");
    std::string out = s_.substr(i_ + 1, end - i_ - 1);
    i_ = end + 1;
    return out;
  }
  uint64_t integer() {
    skip_space();
    if (peek() < '0' || peek() > '9') fail("expected a dimension");
    uint64_t v = 0;
    while (peek() >= '0' && peek() <= '9') {
      const uint64_t digit = static_cast<uint64_t>(peek() - '0');
      if (v > (std::numeric_limits<uint64_t>::max() - digit) / 10) fail("dimension too large");
      v = v * 10 + digit;
      ++i_;
    }
    // Python 2 era files may write long integers as 3L.
    if (peek() == 'L') ++i_;
    return v;
  }
  HeaderValue value_literal() {
    skip_space();
    const char c = peek();
    if (c == '\'' || c == '"') return string_literal();
    if (s_.compare(i_, 4, "True") == 0) {
      i_ += 4;
      return true;
    }
    if (s_.compare(i_, 5, "False") == 0) {
      i_ += 5;
      return false;
    }
    if (c == '(') {
      ++i_;
      std::vector<uint64_t> dims;
      for (;;) {
        skip_space();
        if (peek() == ')') break;
        dims.push_back(integer());
        skip_space();
        if (peek() == ',') {
          ++i_;
          continue;
        }
        if (peek() != ')') fail("expected ',' or ')'");
      }
      ++i_;
      return dims;
    }
    fail("unsupported value (structured dtypes are not read)");
  }

  const std::string& s_;
  const std::string& name_;
  size_t i_ = 0;
};

// The largest header accepted (numpy writes a few hundred bytes).
constexpr size_t kMaxHeaderBytes = size_t(1) << 20;

uint32_t read_le(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

// The header's length follows the magic string and the version: 2 bytes in
// version 1, 4 in versions 2 and 3.
int length_field_bytes(uint8_t major) { return major == 1 ? 2 : 4; }

// What an .npy header says: the dtype and shape, where the data starts and
// how many bytes it takes.
struct NpyLayout {
  std::string descr;
  std::vector<uint64_t> shape;
  int item = 0;  // bytes per element: 2, 4 or 8
  size_t data_offset = 0;
  uint64_t count = 0;  // elements
};

// Where the header at the start of `bytes` ends, read from the fixed
// prefix (magic string, version, header length); 0 when `size` is too
// short to say. parse_layout checks what this does not.
size_t header_end(const uint8_t* bytes, size_t size) {
  if (size < 10) return 0;
  const int length_bytes = length_field_bytes(bytes[6]);
  const size_t prefix = 8 + static_cast<size_t>(length_bytes);
  return size < prefix ? 0 : prefix + read_le(bytes + 8, length_bytes);
}

// Parses the header at the start of `bytes` (at least the magic string and
// the header; the data may follow or not).
NpyLayout parse_layout(const uint8_t* bytes, size_t size, const std::string& name) {
  static const uint8_t kMagic[6] = {0x93, 'N', 'U', 'M', 'P', 'Y'};
  if (size < 10 || std::memcmp(bytes, kMagic, 6) != 0) {
    throw ScanError(name + ": not a NumPy .npy file (no \\x93NUMPY magic)");
  }
  const int major = bytes[6], minor = bytes[7];
  if (major < 1 || major > 3) {
    throw ScanError(name + ": .npy format version " + std::to_string(major) + "." + std::to_string(minor) +
                    " is not supported (1.0, 2.0 and 3.0 are)");
  }
  const int length_bytes = length_field_bytes(uint8_t(major));
  const size_t prefix = 8 + static_cast<size_t>(length_bytes);
  if (size < prefix) throw ScanError(name + ": truncated .npy header");
  const size_t header_length = read_le(bytes + 8, length_bytes);
  if (header_length > kMaxHeaderBytes || size < prefix + header_length) {
    throw ScanError(name + ": truncated .npy header (it declares " + std::to_string(header_length) + " bytes)");
  }
  std::string header(reinterpret_cast<const char*>(bytes + prefix), header_length);
  const auto fields = HeaderParser(header, name).dict();

  auto field = [&](const char* key) -> const HeaderValue& {
    auto it = fields.find(key);
    if (it == fields.end()) throw ScanError(name + ": the .npy header has no '" + key + "': " + header);
    return it->second;
  };
  const auto* descr = std::get_if<std::string>(&field("descr"));
  const auto* fortran = std::get_if<bool>(&field("fortran_order"));
  const auto* shape = std::get_if<std::vector<uint64_t>>(&field("shape"));
  if (!descr || !fortran || !shape) throw ScanError(name + ": malformed .npy header: " + header);

  NpyLayout layout;
  layout.descr = *descr;
  layout.shape = *shape;
  if (descr->size() == 3 && descr->front() == '>' && (*descr)[1] == 'f') {
    throw ScanError(name + ": big-endian data (" + *descr + "); save it little endian (e.g. astype('<f4'))");
  }
  if (*descr == "<f2" || *descr == "=f2") layout.item = 2;
  if (*descr == "<f4" || *descr == "=f4") layout.item = 4;
  if (*descr == "<f8" || *descr == "=f8") layout.item = 8;
  if (layout.item == 0) throw ScanError(name + ": dtype " + *descr + " is not supported (float16, float32 or float64)");
  if (*fortran) {
    throw ScanError(name + ": Fortran-order data; save it in C order (np.ascontiguousarray)");
  }
  layout.count = 1;
  for (uint64_t d : layout.shape) {
    if (d != 0 && layout.count > std::numeric_limits<uint64_t>::max() / 8 / d) {
      throw ScanError(name + ": the shape's element count overflows");
    }
    layout.count *= d;
  }
  layout.data_offset = prefix + header_length;
  return layout;
}

// The data must hold exactly what the shape needs.
void check_data_size(const NpyLayout& layout, uint64_t found, const std::string& name) {
  const uint64_t expected = layout.count * static_cast<uint64_t>(layout.item);
  if (found != expected) {
    throw ScanError(name + ": " + (found < expected ? "truncated" : "trailing bytes") + ": the shape needs " +
                    std::to_string(expected) + " bytes of data, the file holds " + std::to_string(found));
  }
}

// float16 or float64 elements to float32 (float32 is copied as it is).
void convert(const uint8_t* data, int item, uint64_t count, float* values) {
  if (item == 4) {
    std::memcpy(values, data, count * 4);
  } else if (item == 2) {
    for (uint64_t i = 0; i < count; ++i) {
      uint16_t h;
      std::memcpy(&h, data + 2 * i, 2);
      values[i] = half_to_float(h);
    }
  } else {
    for (uint64_t i = 0; i < count; ++i) {
      double d;
      std::memcpy(&d, data + 8 * i, 8);
      values[i] = static_cast<float>(d);
    }
  }
}

}  // namespace

NpyArray parse_npy(const std::vector<uint8_t>& bytes, const std::string& name) {
  const NpyLayout layout = parse_layout(bytes.data(), bytes.size(), name);
  check_data_size(layout, bytes.size() - layout.data_offset, name);
  NpyArray array;
  array.descr = layout.descr;
  array.shape = layout.shape;
  array.values.resize(layout.count);
  convert(bytes.data() + layout.data_offset, layout.item, layout.count, array.values.data());
  return array;
}

// Reads the header first, then the data straight into the values (float32)
// or through one buffer of the file's element type: a mesh's probabilities
// are hundreds of megabytes, and every fresh page costs a fault.
NpyArray read_npy(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw ScanError(name + ": cannot open");
  const std::streamoff size = in.tellg();
  if (size < 0) throw ScanError(name + ": cannot tell its size");
  in.seekg(0);
  auto read = [&](void* into, uint64_t bytes) {
    if (bytes && !in.read(static_cast<char*>(into), std::streamsize(bytes))) throw ScanError(name + ": read error");
  };
  // The prefix, then the header as long as the prefix says it is (numpy
  // writes a few hundred bytes): nothing of the data is read twice.
  std::vector<uint8_t> head(static_cast<size_t>(std::min<std::streamoff>(size, 12)));
  read(head.data(), head.size());
  const size_t end = header_end(head.data(), head.size());
  if (end > head.size() && end <= 12 + kMaxHeaderBytes && std::streamoff(end) <= size) {
    const size_t from = head.size();
    head.resize(end);
    read(head.data() + from, end - from);
  }
  const NpyLayout layout = parse_layout(head.data(), head.size(), name);
  check_data_size(layout, uint64_t(size) - layout.data_offset, name);
  NpyArray array;
  array.descr = layout.descr;
  array.shape = layout.shape;
  array.values.resize(layout.count);
  const uint64_t data_bytes = layout.count * uint64_t(layout.item);
  in.seekg(std::streamoff(layout.data_offset));
  if (layout.item == 4) {
    read(array.values.data(), data_bytes);
  } else {
    std::vector<uint8_t> data(data_bytes);
    read(data.data(), data_bytes);
    convert(data.data(), layout.item, layout.count, array.values.data());
  }
  return array;
}

}  // namespace semfuse::host
