#pragma once
// The sidecar protocol (docs/sidecar.md), shared by the host's client and
// the tests' fake sidecar; tools/sidecar/protocol.mjs is the Node side.
// A message is a 24-byte little-endian header, `json_bytes` of UTF-8 JSON
// (what the message says), then `data_bytes` of binary data (the tensors
// the JSON describes by offset and length, each 8-byte aligned). Decoding
// works on bytes in memory, so tests/fuzz feeds it messages directly.

#include <array>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace semfuse::host {

inline constexpr uint32_t kSidecarMagic = 0x43534653;  // "SFSC" in the byte stream
inline constexpr uint16_t kSidecarProtocolVersion = 1;
inline constexpr size_t kSidecarHeaderBytes = 24;
inline constexpr uint32_t kSidecarMaxJsonBytes = 16u << 20;
inline constexpr uint64_t kSidecarMaxDataBytes = 4ull << 30;

enum class SidecarMessage : uint16_t {
  hello = 1,     // sidecar -> host, once at start: it runs and speaks this version
  load = 2,      // host -> sidecar: {"model": path}
  loaded = 3,    // {"inputs": [names], "outputs": [names], "load_ms"}
  infer = 4,     // {"inputs": [tensor...]} + data
  result = 5,    // {"outputs": [tensor...], "inference_ms"} + data
  shutdown = 6,  // host -> sidecar: answer bye and exit
  bye = 7,
  error = 8,     // sidecar -> host: {"message", "fatal"?}, in place of the answer
};
std::string sidecar_message_name(uint16_t type);

struct SidecarHeader {
  uint16_t type = 0;
  uint32_t sequence = 0;  // a request's number; its answer carries the same
  uint32_t json_bytes = 0;
  uint64_t data_bytes = 0;
};

class SidecarProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::array<uint8_t, kSidecarHeaderBytes> encode_sidecar_header(const SidecarHeader& header);
// Throws SidecarProtocolError for a wrong magic or version, or a part over its limit.
SidecarHeader decode_sidecar_header(const uint8_t* bytes);

// Tensor element types, named as ONNX Runtime's JavaScript API names them.
enum class TensorType { float32, float16, float64, int64, int32, int8, uint8, boolean };
const char* tensor_type_name(TensorType type);
size_t tensor_element_bytes(TensorType type);
// Throws SidecarProtocolError for an unknown name.
TensorType parse_tensor_type(const std::string& name);

// A tensor in caller-owned memory (a request's input, or a view of an answer).
struct TensorView {
  std::string name;
  TensorType type = TensorType::float32;
  std::vector<int64_t> dims;
  const void* data = nullptr;
  size_t bytes = 0;

  size_t element_count() const;
  std::string shape_text() const;  // "[1,20,120,160]"
  template <typename T>
  const T* as() const { return static_cast<const T*>(data); }
};

// The tensors a message's JSON describes (`descriptions`: an array of
// {"name", "type", "dims", "offset", "bytes"}) as views into its data part,
// `data` of `data_bytes`. Throws SidecarProtocolError naming the output when
// a description is malformed, lies outside the data, or its byte count is
// not what its shape and type need.
std::vector<TensorView> decode_sidecar_tensors(const nlohmann::json& descriptions, const uint8_t* data,
                                               uint64_t data_bytes);

}  // namespace semfuse::host
