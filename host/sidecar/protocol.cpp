#include "host/sidecar/protocol.h"

#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

namespace semfuse::host {
namespace {

template <typename T>
void put(uint8_t* at, T value) {
  for (size_t i = 0; i < sizeof(T); ++i) at[i] = static_cast<uint8_t>(static_cast<uint64_t>(value) >> (8 * i));
}
template <typename T>
T get(const uint8_t* at) {
  uint64_t v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v |= static_cast<uint64_t>(at[i]) << (8 * i);
  return static_cast<T>(v);
}

struct TypeInfo {
  TensorType type;
  const char* name;
  size_t bytes;
};
constexpr TypeInfo kTypes[] = {
    {TensorType::float32, "float32", 4}, {TensorType::float16, "float16", 2}, {TensorType::float64, "float64", 8},
    {TensorType::int64, "int64", 8},     {TensorType::int32, "int32", 4},     {TensorType::int8, "int8", 1},
    {TensorType::uint8, "uint8", 1},     {TensorType::boolean, "bool", 1},
};

// An integer field of a tensor description, in T's range. The JSON
// library's get<> would convert a fraction or a negative number silently,
// and a number beyond T's range (undefined behaviour) to anything.
template <typename T>
T integer(const nlohmann::json& v, const char* key, const std::string& tensor) {
  constexpr uint64_t max = static_cast<uint64_t>(std::numeric_limits<T>::max());
  const bool in_range = v.is_number_unsigned() ? v.get<uint64_t>() <= max : std::is_signed_v<T> && v.is_number_integer();
  if (!in_range) {
    throw SidecarProtocolError("output '" + tensor + "': \"" + key + "\" holds " + v.dump() + ", not " +
                               (std::is_signed_v<T> ? "an integer" : "a whole number"));
  }
  return v.get<T>();
}

}  // namespace

std::string sidecar_message_name(uint16_t type) {
  static const char* const names[] = {"?", "hello", "load", "loaded", "infer", "result", "shutdown", "bye", "error"};
  if (type >= 1 && type <= 8) return names[type];
  return "type " + std::to_string(type);
}

std::array<uint8_t, kSidecarHeaderBytes> encode_sidecar_header(const SidecarHeader& h) {
  std::array<uint8_t, kSidecarHeaderBytes> out{};
  put<uint32_t>(out.data(), kSidecarMagic);
  put<uint16_t>(out.data() + 4, kSidecarProtocolVersion);
  put<uint16_t>(out.data() + 6, h.type);
  put<uint32_t>(out.data() + 8, h.sequence);
  put<uint32_t>(out.data() + 12, h.json_bytes);
  put<uint64_t>(out.data() + 16, h.data_bytes);
  return out;
}

SidecarHeader decode_sidecar_header(const uint8_t* bytes) {
  const uint32_t magic = get<uint32_t>(bytes);
  if (magic != kSidecarMagic) {
    char text[64];
    std::snprintf(text, sizeof text, "bad magic 0x%08x (expected 0x%08x)", magic, kSidecarMagic);
    throw SidecarProtocolError(text);
  }
  const uint16_t version = get<uint16_t>(bytes + 4);
  if (version != kSidecarProtocolVersion) {
    throw SidecarProtocolError("protocol version " + std::to_string(version) + ", expected " +
                               std::to_string(kSidecarProtocolVersion));
  }
  SidecarHeader h;
  h.type = get<uint16_t>(bytes + 6);
  h.sequence = get<uint32_t>(bytes + 8);
  h.json_bytes = get<uint32_t>(bytes + 12);
  h.data_bytes = get<uint64_t>(bytes + 16);
  if (h.json_bytes > kSidecarMaxJsonBytes) {
    throw SidecarProtocolError("JSON part of " + std::to_string(h.json_bytes) + " bytes is over the limit");
  }
  if (h.data_bytes > kSidecarMaxDataBytes) {
    throw SidecarProtocolError("data part of " + std::to_string(h.data_bytes) + " bytes is over the limit");
  }
  return h;
}

const char* tensor_type_name(TensorType type) {
  for (const TypeInfo& t : kTypes) {
    if (t.type == type) return t.name;
  }
  return "?";
}

size_t tensor_element_bytes(TensorType type) {
  for (const TypeInfo& t : kTypes) {
    if (t.type == type) return t.bytes;
  }
  return 0;
}

TensorType parse_tensor_type(const std::string& name) {
  for (const TypeInfo& t : kTypes) {
    if (name == t.name) return t.type;
  }
  throw SidecarProtocolError("unknown tensor element type '" + name + "'");
}

size_t TensorView::element_count() const {
  size_t n = 1;
  for (int64_t d : dims) n *= d > 0 ? static_cast<size_t>(d) : 0;
  return n;
}

std::vector<TensorView> decode_sidecar_tensors(const nlohmann::json& descriptions, const uint8_t* data,
                                               uint64_t data_bytes) {
  std::vector<TensorView> views;
  try {
    for (const nlohmann::json& d : descriptions) {
      TensorView t;
      t.name = d.at("name").get<std::string>();
      t.type = parse_tensor_type(d.at("type").get<std::string>());
      const nlohmann::json& dims = d.at("dims");
      if (!dims.is_array()) throw SidecarProtocolError("output '" + t.name + "': \"dims\" is not an array");
      for (const nlohmann::json& dim : dims) t.dims.push_back(integer<int64_t>(dim, "dims", t.name));
      const uint64_t offset = integer<uint64_t>(d.at("offset"), "offset", t.name);
      t.bytes = integer<size_t>(d.at("bytes"), "bytes", t.name);
      // Compared without adding: offset + bytes could wrap past zero.
      if (offset % 8 != 0 || offset > data_bytes || t.bytes > data_bytes - offset) {
        throw SidecarProtocolError("output '" + t.name + "' outside its data");
      }
      // The shape's byte count, multiplied out without wrapping, so that
      // element_count() of every view handed back is exact.
      uint64_t need = tensor_element_bytes(t.type);
      for (int64_t dim : t.dims) {
        if (dim < 0) throw SidecarProtocolError("output '" + t.name + "' of negative size " + t.shape_text());
        if (dim != 0 && need > std::numeric_limits<uint64_t>::max() / static_cast<uint64_t>(dim)) {
          throw SidecarProtocolError("output '" + t.name + "' of size " + t.shape_text() +
                                     ", more elements than memory holds");
        }
        need *= static_cast<uint64_t>(dim);
      }
      if (need != t.bytes) {
        throw SidecarProtocolError("output '" + t.name + "' of " + std::to_string(t.bytes) + " bytes for " +
                                   t.shape_text() + " " + tensor_type_name(t.type));
      }
      t.data = data + offset;
      views.push_back(std::move(t));
    }
  } catch (const nlohmann::json::exception& e) {
    throw SidecarProtocolError(std::string("malformed output descriptions: ") + e.what());
  }
  return views;
}

std::string TensorView::shape_text() const {
  std::string s = "[";
  for (size_t i = 0; i < dims.size(); ++i) {
    if (i) s += ',';
    s += std::to_string(dims[i]);  // appended apart: GCC 12's false -Wrestrict (bug 105329)
  }
  return s + "]";
}

}  // namespace semfuse::host
