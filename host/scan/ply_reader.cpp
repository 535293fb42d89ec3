#include "host/scan/ply_reader.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

#include "host/scan/message_text.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

struct TypeInfo {
  PlyType type;
  const char* name;  // the PLY 1.0 name
  const char* alias;  // the sized name many writers use
  size_t size;
};

constexpr TypeInfo kTypes[] = {
    {PlyType::Int8, "char", "int8", 1},       {PlyType::UInt8, "uchar", "uint8", 1},
    {PlyType::Int16, "short", "int16", 2},    {PlyType::UInt16, "ushort", "uint16", 2},
    {PlyType::Int32, "int", "int32", 4},      {PlyType::UInt32, "uint", "uint32", 4},
    {PlyType::Float32, "float", "float32", 4}, {PlyType::Float64, "double", "float64", 8},
};

const TypeInfo& info_of(PlyType t) { return kTypes[static_cast<size_t>(t)]; }

std::optional<PlyType> parse_type(const std::string& word) {
  for (const TypeInfo& t : kTypes) {
    if (word == t.name || word == t.alias) return t.type;
  }
  return std::nullopt;
}

// The bytes of a file that cannot be mapped (a pipe, a device, an empty
// file), through the stream's own buffering.
std::string read_through_stream(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScanError(path.string() + ": cannot open");
  std::string bytes;
  try {
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (const std::ios_base::failure& e) {  // the stream buffer's own read errors
    throw ScanError(path.string() + ": read failed: " + e.what());
  }
  if (in.bad()) throw ScanError(path.string() + ": read failed");
  return bytes;
}

// Parses the header; `data_start` receives the offset of the first data byte.
PlyHeader parse_header(const std::filesystem::path& path, std::string_view bytes, size_t& data_start) {
  const std::string where = path.string() + ": bad PLY header: ";
  size_t pos = 0;
  size_t line_number = 0;
  auto next_line = [&](std::string& line) {
    if (pos >= bytes.size()) return false;
    size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) end = bytes.size();
    line.assign(bytes.substr(pos, end - pos));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = std::min(end + 1, bytes.size());
    ++line_number;
    return true;
  };

  std::string line;
  if (!next_line(line) || line != "ply") throw ScanError(path.string() + ": not a PLY file (no 'ply' magic line)");
  PlyHeader header;
  bool have_format = false;
  while (true) {
    if (!next_line(line)) throw ScanError(where + "no end_header line");
    const std::string at = "line " + std::to_string(line_number) + " '" + printable(line) + "': ";
    std::istringstream s(line);
    std::string word;
    s >> word;
    if (word.empty() || word == "comment" || word == "obj_info") continue;
    if (word == "end_header") break;
    if (word == "format") {
      std::string format, version;
      s >> format >> version;
      if (format == "ascii") {
        header.ascii = true;
      } else if (format == "binary_little_endian") {
        header.ascii = false;
      } else if (format == "binary_big_endian") {
        throw ScanError(path.string() + ": binary_big_endian PLY is not supported (ascii and binary_little_endian are)");
      } else {
        throw ScanError(where + at + "unknown format");
      }
      if (version != "1.0") throw ScanError(where + at + "unknown version (expected 1.0)");
      have_format = true;
    } else if (word == "element") {
      PlyElement e;
      std::string count;
      s >> e.name >> count;
      size_t n = 0;
      const auto [end, ec] = std::from_chars(count.data(), count.data() + count.size(), n);
      if (e.name.empty() || count.empty() || ec != std::errc() || end != count.data() + count.size()) {
        throw ScanError(where + at + "expected 'element NAME COUNT'");
      }
      e.count = n;
      // Decoded columns are keyed by element name as well: a second element
      // of the name would mix its records into the first's columns.
      if (header.find(e.name)) throw ScanError(where + at + "element '" + e.name + "' declared twice");
      header.elements.push_back(std::move(e));
    } else if (word == "property") {
      if (header.elements.empty()) throw ScanError(where + at + "property before any element");
      PlyProperty p;
      std::string type;
      s >> type;
      if (type == "list") {
        std::string count_type, item_type;
        s >> count_type >> item_type >> p.name;
        const auto ct = parse_type(count_type), it = parse_type(item_type);
        if (!ct || !it || p.name.empty()) throw ScanError(where + at + "expected 'property list COUNT_TYPE ITEM_TYPE NAME'");
        if (*ct == PlyType::Float32 || *ct == PlyType::Float64) {
          throw ScanError(where + at + "a list count must have an integer type");
        }
        p.is_list = true;
        p.count_type = *ct;
        p.type = *it;
      } else {
        s >> p.name;
        const auto t = parse_type(type);
        if (!t) throw ScanError(where + at + "unknown property type '" + printable(type) + "'");
        if (p.name.empty()) throw ScanError(where + at + "property without a name");
        p.type = *t;
      }
      // Decoded columns are keyed by name, so a second one would mix its
      // values into the first's.
      if (header.elements.back().find(p.name)) {
        throw ScanError(where + at + "property '" + printable(p.name) + "' declared twice");
      }
      header.elements.back().properties.push_back(std::move(p));
    } else {
      throw ScanError(where + at + "unknown keyword '" + printable(word) + "'");
    }
  }
  if (!have_format) throw ScanError(where + "no format line");
  data_start = pos;
  return header;
}

// Binary values are copied byte for byte into the host's types.
static_assert(std::endian::native == std::endian::little, "PLY data is little endian, and so must the host be");

// The data after the header, one value at a time, in either encoding.
class ValueStream {
 public:
  ValueStream(std::string_view bytes, size_t start, bool ascii) : bytes_(bytes), pos_(start), ascii_(ascii) {}

  // False when the data ended; throws (via `fail`) on a malformed token.
  template <typename Fail>
  bool next(PlyType type, double& out, Fail&& fail) {
    return ascii_ ? next_token(out, fail) : next_binary(type, out);
  }

  // Binary only: the next n bytes, or nullptr (consuming nothing) where
  // fewer are left.
  const char* take(size_t n) {
    if (remaining() < n) return nullptr;
    const char* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }

  size_t remaining() const { return bytes_.size() - pos_; }

 private:
  bool next_binary(PlyType type, double& out) {
    const char* p = take(info_of(type).size);
    if (!p) return false;
    switch (type) {
      case PlyType::Int8: out = load<int8_t>(p); break;
      case PlyType::UInt8: out = load<uint8_t>(p); break;
      case PlyType::Int16: out = load<int16_t>(p); break;
      case PlyType::UInt16: out = load<uint16_t>(p); break;
      case PlyType::Int32: out = load<int32_t>(p); break;
      case PlyType::UInt32: out = load<uint32_t>(p); break;
      case PlyType::Float32: out = load<float>(p); break;
      case PlyType::Float64: out = load<double>(p); break;
    }
    return true;
  }

  template <typename Fail>
  bool next_token(double& out, Fail&& fail) {
    auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; };
    while (pos_ < bytes_.size() && space(bytes_[pos_])) ++pos_;
    if (pos_ >= bytes_.size()) return false;
    size_t end = pos_;
    while (end < bytes_.size() && !space(bytes_[end])) ++end;
    const char* first = bytes_.data() + pos_;
    const char* last = bytes_.data() + end;
    // from_chars rejects a leading '+', which some writers emit.
    if (*first == '+') ++first;
    const auto [stop, ec] = std::from_chars(first, last, out);
    if (ec != std::errc() || stop != last) fail("'" + printable(bytes_.substr(pos_, end - pos_)) + "' is not a number");
    pos_ = end;
    return true;
  }

  template <typename T>
  static double load(const char* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));  // PLY data is unaligned
    return static_cast<double>(v);
  }

  std::string_view bytes_;
  size_t pos_;
  bool ascii_;
};

// Appends n binary values of the column's type, copied from p. An empty
// list appends nothing (and an empty column's data() may be null, which
// memcpy must not be given even for no bytes).
void append_binary(PlyColumn& column, const char* p, size_t n) {
  if (n == 0) return;
  std::visit(
      [&](auto& values) {
        const size_t old = values.size();
        values.resize(old + n);
        std::memcpy(values.data() + old, p, n * sizeof(values[0]));
      },
      column.values());
}

// Fills the column with `count` binary values of its type, the first at p
// and each `stride` bytes after the one before: one property of a
// fixed-size element, all its records at once.
void fill_binary_strided(PlyColumn& column, const char* p, size_t count, size_t stride) {
  std::visit(
      [&](auto& values) {
        values.resize(count);
        for (size_t r = 0; r < count; ++r) std::memcpy(&values[r], p + r * stride, sizeof(values[0]));
      },
      column.values());
}

void reserve_values(PlyColumn& column, size_t n) {
  std::visit([n](auto& values) { values.reserve(n); }, column.values());
}

PlyColumn::Values values_of_type(PlyType type) {
  switch (type) {
    case PlyType::Int8: return std::vector<int8_t>();
    case PlyType::UInt8: return std::vector<uint8_t>();
    case PlyType::Int16: return std::vector<int16_t>();
    case PlyType::UInt16: return std::vector<uint16_t>();
    case PlyType::Int32: return std::vector<int32_t>();
    case PlyType::UInt32: return std::vector<uint32_t>();
    case PlyType::Float32: return std::vector<float>();
    case PlyType::Float64: break;
  }
  return std::vector<double>();
}

bool is_integer_type(PlyType t) { return t != PlyType::Float32 && t != PlyType::Float64; }

}  // namespace

const PlyProperty* PlyElement::find(const std::string& property) const {
  for (const PlyProperty& p : properties) {
    if (p.name == property) return &p;
  }
  return nullptr;
}

const PlyElement* PlyHeader::find(const std::string& element) const {
  for (const PlyElement& e : elements) {
    if (e.name == element) return &e;
  }
  return nullptr;
}

const char* ply_type_name(PlyType type) { return info_of(type).name; }

PlyColumn::PlyColumn(PlyType type) : values_(values_of_type(type)) {}

size_t PlyColumn::size() const {
  return visit([](const auto& values) { return values.size(); });
}

double PlyColumn::operator[](size_t i) const {
  return visit([i](const auto& values) { return static_cast<double>(values[i]); });
}

PlyFile::PlyFile(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  // A folder opens as a stream, and reading it throws a message naming nothing.
  if (std::filesystem::is_directory(path, ec)) throw ScanError(path.string() + ": is a folder, not a PLY file");
  // A regular file is mapped, not copied: the copy's fresh pages cost more
  // than decoding it (host/runtime/mapped_file.h).
  mapped_ = MappedFile::map(path);
  if (mapped_) {
    bytes_ = mapped_->bytes();
  } else {
    read_ = read_through_stream(path);
    bytes_ = read_;
  }
  header_ = parse_header(path_, bytes_, data_start_);
}

PlyContents read_ply_contents(const std::filesystem::path& path, const PlyRequest& request) {
  return PlyFile(path).decode(request);
}

PlyContents PlyFile::decode(const PlyRequest& request) const {
  const std::filesystem::path& path = path_;
  PlyContents out;
  out.header = header_;
  ValueStream values(bytes_, data_start_, out.header.ascii);

  for (const PlyElement& element : out.header.elements) {
    // Records without properties take no bytes: there is nothing to read,
    // whatever count the header gives.
    if (element.properties.empty()) continue;
    const auto wanted_it = request.find(element.name);
    const std::set<std::string> wanted = wanted_it == request.end()
                                             ? std::set<std::string>{}
                                             : std::set<std::string>(wanted_it->second.begin(), wanted_it->second.end());
    size_t record = 0;
    auto where = [&]() {
      return path.string() + ": " + printable(element.name) + " " + std::to_string(record) + " of " +
             std::to_string(element.count);
    };
    auto fail = [&](const std::string& what) { throw ScanError(where() + ": " + what); };
    auto truncated = [&]() {
      throw ScanError(path.string() + ": truncated PLY: the data ends in " + printable(element.name) + " " +
                      std::to_string(record) + " of " + std::to_string(element.count));
    };

    // A fixed-size binary element must fit in what is left: checked by
    // division, since count * size can wrap, and before reserving, so a
    // lying header neither allocates terabytes nor reads past the data.
    // (Any other element's records each take at least min_bytes, so reading
    // them ends, at the latest, when the data does.)
    size_t min_bytes = 0;
    bool fixed = !out.header.ascii;
    for (const PlyProperty& p : element.properties) {
      if (p.is_list) fixed = false;
      min_bytes += info_of(p.is_list ? p.count_type : p.type).size;
    }
    if (fixed && element.count > values.remaining() / min_bytes) {
      record = values.remaining() / min_bytes;
      truncated();
    }
    // An ascii record takes at least two characters (a digit and a space).
    const size_t reserve = std::min(element.count, values.remaining() / (out.header.ascii ? 2 : min_bytes) + 1);

    // Where each wanted property's values go (nullptr: skipped), held in
    // the property's own type from binary data, as double from ascii.
    std::vector<PlyColumn*> scalar_sink(element.properties.size(), nullptr);
    std::vector<PlyList*> list_sink(element.properties.size(), nullptr);
    for (size_t i = 0; i < element.properties.size(); ++i) {
      const PlyProperty& p = element.properties[i];
      if (!wanted.count(p.name)) continue;
      const PlyColumn column(out.header.ascii ? PlyType::Float64 : p.type);
      if (p.is_list) {
        list_sink[i] = &out.lists[element.name].emplace(p.name, PlyList{{}, column}).first->second;
        list_sink[i]->offsets.reserve(reserve + 1);
        list_sink[i]->offsets.push_back(0);
        // A binary record's items take what its properties' minimum leaves.
        if (!out.header.ascii && element.count <= values.remaining() / min_bytes) {
          reserve_values(list_sink[i]->items,
                         (values.remaining() - element.count * min_bytes) / info_of(p.type).size);
        }
      } else {
        scalar_sink[i] = &out.scalars[element.name].emplace(p.name, column).first->second;
        if (!fixed) reserve_values(*scalar_sink[i], reserve);
      }
    }

    if (fixed) {
      // Every record is there (checked above) and at the same offsets:
      // each wanted property is copied out in one strided pass.
      const char* first = values.take(element.count * min_bytes);
      size_t offset = 0;
      for (size_t i = 0; i < element.properties.size(); ++i) {
        if (scalar_sink[i]) fill_binary_strided(*scalar_sink[i], first + offset, element.count, min_bytes);
        offset += info_of(element.properties[i].type).size;
      }
      continue;
    }

    for (record = 0; record < element.count; ++record) {
      for (size_t i = 0; i < element.properties.size(); ++i) {
        const PlyProperty& p = element.properties[i];
        double v = 0;
        if (!p.is_list) {
          if (out.header.ascii) {
            if (!values.next(p.type, v, fail)) truncated();
            if (scalar_sink[i]) scalar_sink[i]->get_if<double>()->push_back(v);
          } else {
            const char* bytes = values.take(info_of(p.type).size);
            if (!bytes) truncated();
            if (scalar_sink[i]) append_binary(*scalar_sink[i], bytes, 1);
          }
          continue;
        }
        double count = 0;
        if (!values.next(p.count_type, count, fail)) truncated();
        if (count < 0 || count > 4294967295.0 || count != std::floor(count)) {
          fail("list '" + printable(p.name) + "' has a bad item count");
        }
        const size_t n = static_cast<size_t>(count);
        PlyList* list = list_sink[i];
        if (out.header.ascii) {
          for (size_t k = 0; k < n; ++k) {
            if (!values.next(p.type, v, fail)) truncated();
            if (is_integer_type(p.type) && v != std::floor(v)) {
              std::ostringstream text;
              text << std::setprecision(10) << v;
              fail("list '" + printable(p.name) + "' item " + text.str() + " is not an integer");
            }
            if (list) list->items.get_if<double>()->push_back(v);
          }
        } else {
          if (n > values.remaining() / info_of(p.type).size) truncated();
          const char* items = values.take(n * info_of(p.type).size);
          if (list) append_binary(list->items, items, n);
        }
        if (list) list->offsets.push_back(list->items.size());
      }
    }
  }
  return out;
}

}  // namespace semfuse::host
