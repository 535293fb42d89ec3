#pragma once
// semfuse's one PLY reader. It reads files whose exact layout we do not
// control: the ScanNet meshes (VCGLIB's binary little-endian output),
// hand-written ascii files, anything that adds properties or elements we
// have no use for, and semfuse's own mesh.ply read back
// (host/io/ply_mesh_reader.h). It walks every element in file order,
// skipping by type what the caller did not ask for, and hands back each
// requested property as a column: in the property's own type from a binary
// file (a float stays 4 bytes, not the 8 of a double: decoding a large mesh
// is mostly memory traffic), in double from an ascii one (a token may lie
// outside its declared type, so callers check ranges on the values
// themselves). Either way a column's values read as double exactly.
//
// It lives in host/scan, the lowest of its users: host/io reads meshes
// through it and sits above host/scan (host/io -> host/semantics ->
// host/scan), so a reader in host/io could not serve ScanNet's ground truth.
//
// Headers are not trusted: a fixed-size binary element's count is checked
// against the bytes left (by division, as count * size can wrap) before
// anything is read or allocated; any other record consumes at least a byte
// and nothing is reserved beyond what the bytes left could fill, so a count
// no file could hold fails, at the latest where the data ends, instead of
// wrapping or running on.
// Every error is a ScanError naming the file and what is wrong: a bad header,
// an unknown type, an unsupported format, data that ends early, a token that
// is not a number.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "host/runtime/mapped_file.h"

namespace semfuse::host {

enum class PlyType : uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;  // the items' type for a list
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;  // lists only
};

struct PlyElement {
  std::string name;
  size_t count = 0;
  std::vector<PlyProperty> properties;
  const PlyProperty* find(const std::string& property) const;
};

struct PlyHeader {
  bool ascii = false;  // otherwise binary little endian
  std::vector<PlyElement> elements;
  const PlyElement* find(const std::string& element) const;
};

// One property's values, record after record, held as `type()`: the
// property's own type from a binary file, Float64 from an ascii one.
class PlyColumn {
 public:
  // The alternatives in PlyType's order, so that index() is the type.
  using Values = std::variant<std::vector<int8_t>, std::vector<uint8_t>, std::vector<int16_t>, std::vector<uint16_t>,
                              std::vector<int32_t>, std::vector<uint32_t>, std::vector<float>, std::vector<double>>;

  explicit PlyColumn(PlyType type = PlyType::Float64);

  PlyType type() const { return static_cast<PlyType>(values_.index()); }
  size_t size() const;
  // Value i as double, exact for every type.
  double operator[](size_t i) const;
  // The values when held as T, else nullptr: for callers that take the
  // common layout without converting (or move it out).
  template <typename T>
  const std::vector<T>* get_if() const { return std::get_if<std::vector<T>>(&values_); }
  template <typename T>
  std::vector<T>* get_if() { return std::get_if<std::vector<T>>(&values_); }
  // Calls f with the values as the std::vector<T> they are held in.
  template <typename F>
  decltype(auto) visit(F&& f) const { return std::visit(std::forward<F>(f), values_); }

  // For the reader, which fills the column in place.
  Values& values() { return values_; }

 private:
  Values values_;
};

// All the items of one list property, record after record.
struct PlyList {
  std::vector<size_t> offsets;  // record r's items are items[offsets[r] .. offsets[r+1])
  PlyColumn items;
};

struct PlyContents {
  PlyHeader header;
  // element -> property -> one value per record; only requested properties
  // that the file declares appear.
  std::map<std::string, std::map<std::string, PlyColumn>> scalars;
  std::map<std::string, std::map<std::string, PlyList>> lists;
};

// element name -> the properties wanted from it.
using PlyRequest = std::map<std::string, std::vector<std::string>>;

// A PLY file in memory (mapped where it is a regular file, else read) with
// its header parsed, for callers that check the header before they decide
// what to decode.
class PlyFile {
 public:
  // Reads `path` (ascii or binary little endian) and parses its header;
  // throws ScanError naming the file when it cannot.
  explicit PlyFile(const std::filesystem::path& path);
  // bytes_ may point into read_, which a move could relocate.
  PlyFile(const PlyFile&) = delete;
  PlyFile& operator=(const PlyFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const PlyHeader& header() const { return header_; }
  // Decodes the requested properties; throws ScanError naming the file and
  // the record when the data is short or malformed.
  PlyContents decode(const PlyRequest& request) const;

 private:
  std::filesystem::path path_;
  std::optional<MappedFile> mapped_;
  std::string read_;  // the bytes of a file that could not be mapped
  std::string_view bytes_;
  size_t data_start_ = 0;
  PlyHeader header_;
};

// PlyFile(path).decode(request).
PlyContents read_ply_contents(const std::filesystem::path& path, const PlyRequest& request);

// The PLY spelling of a type ("uchar", "float", ...), for messages.
const char* ply_type_name(PlyType type);

}  // namespace semfuse::host
