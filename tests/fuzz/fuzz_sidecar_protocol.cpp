// One message of the sidecar protocol (host/sidecar/protocol.h) as the
// host receives it: the 24-byte header, the JSON, the data part, and the
// tensors the JSON's "outputs" describe. Every tensor handed back must hold
// what its shape says (multiplied out without wrapping) and is read whole,
// so that a view outside the data part is an AddressSanitizer report.
#include <cstring>
#include <nlohmann/json.hpp>
#include <vector>

#include "fuzz_support.h"
#include "host/sidecar/protocol.h"

using namespace semfuse;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < host::kSidecarHeaderBytes) return 0;
  host::SidecarHeader header;
  try {
    header = host::decode_sidecar_header(data);
  } catch (const host::SidecarProtocolError& e) {
    fuzz::check_refusal(e.what(), "");
    return 0;
  }
  // The client reads exactly this much more; a shorter stream is a pipe
  // that closed early, which is not the decoder's to see.
  const size_t rest = size - host::kSidecarHeaderBytes;
  if (header.json_bytes > rest || header.data_bytes > rest - header.json_bytes) return 0;
  const char* text = reinterpret_cast<const char*>(data) + host::kSidecarHeaderBytes;
  // The client's receive buffer: whole 8-byte words, so tensors are aligned.
  std::vector<uint64_t> buffer((header.data_bytes + 7) / 8);
  if (header.data_bytes) std::memcpy(buffer.data(), text + header.json_bytes, header.data_bytes);
  nlohmann::json json;
  try {
    json = header.json_bytes ? nlohmann::json::parse(text, text + header.json_bytes) : nlohmann::json::object();
  } catch (const nlohmann::json::exception&) {
    return 0;  // the client's "sent malformed JSON"
  }
  if (!json.is_object() || !json.contains("outputs")) return 0;
  fuzz::expect_clean<host::SidecarProtocolError>("", [&] {
    const auto* bytes = reinterpret_cast<const uint8_t*>(buffer.data());
    for (const host::TensorView& t : host::decode_sidecar_tensors(json["outputs"], bytes, header.data_bytes)) {
      // The shape, multiplied out without wrapping, must be what the bytes hold.
      uint64_t need = host::tensor_element_bytes(t.type);
      for (int64_t d : t.dims) {
        if (d < 0 || __builtin_mul_overflow(need, static_cast<uint64_t>(d), &need)) {
          fuzz::finding("output '" + t.name + "' accepted with shape " + t.shape_text());
        }
      }
      if (need != t.bytes) fuzz::finding("output '" + t.name + "' holds another size than its shape says");
      fuzz::touch(t.data, t.bytes);
    }
  });
  return 0;
}
