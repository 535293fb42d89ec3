// A stand-in for tools/sidecar/sidecar.mjs that speaks the same protocol
// and misbehaves on request, for the failure tests (test_sidecar.cpp and
// the CLI's): it answers load with the names it is given and infer with
// deterministic logits, and can exit before its hello, crash or hang after
// N inferences, answer with a wrong shape, refuse a model or send garbage.
//
//   semfuse_fake_sidecar [--inputs a,b] [--output NAME] [--classes C] [--size WxH]
//                        [--exit-at-start CODE] [--crash-after N] [--hang-after N]
//                        [--wrong-shape-after N] [--refuse-load] [--garbage-after N]
//
// Logits: pixel (u, v) of the output has class (u + v) % C at 4, others 0.
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "host/sidecar/protocol.h"

using namespace semfuse::host;

namespace {

bool read_exact(void* data, size_t n) {
  char* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t got = ::read(0, p, n);
    if (got <= 0) return false;
    p += got;
    n -= static_cast<size_t>(got);
  }
  return true;
}

void write_all(const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t put = ::write(1, p, n);
    if (put <= 0) std::exit(9);
    p += put;
    n -= static_cast<size_t>(put);
  }
}

void send(SidecarMessage type, uint32_t sequence, const nlohmann::json& json, const std::vector<float>& data = {}) {
  const std::string text = json.dump();
  SidecarHeader h;
  h.type = static_cast<uint16_t>(type);
  h.sequence = sequence;
  h.json_bytes = static_cast<uint32_t>(text.size());
  h.data_bytes = data.size() * sizeof(float);
  const auto header = encode_sidecar_header(h);
  write_all(header.data(), header.size());
  write_all(text.data(), text.size());
  write_all(data.data(), data.size() * sizeof(float));
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= s.size()) {
    const size_t comma = s.find(',', start);
    out.push_back(s.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> inputs{"rgb"};
  std::string output = "logits";
  int classes = 3, width = 8, height = 6;
  long exit_at_start = -1, crash_after = -1, hang_after = -1, wrong_after = -1, garbage_after = -1;
  bool refuse_load = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) std::exit(64);
      return argv[++i];
    };
    if (a == "--inputs") inputs = split(next());
    else if (a == "--output") output = next();
    else if (a == "--classes") classes = std::atoi(next().c_str());
    else if (a == "--size") std::sscanf(next().c_str(), "%dx%d", &width, &height);
    else if (a == "--exit-at-start") exit_at_start = std::atol(next().c_str());
    else if (a == "--crash-after") crash_after = std::atol(next().c_str());
    else if (a == "--hang-after") hang_after = std::atol(next().c_str());
    else if (a == "--wrong-shape-after") wrong_after = std::atol(next().c_str());
    else if (a == "--garbage-after") garbage_after = std::atol(next().c_str());
    else if (a == "--refuse-load") refuse_load = true;
    else if (a == "--threads") next();
    else return 64;
  }
  if (exit_at_start >= 0) {
    std::fprintf(stderr, "fake sidecar: cannot load onnxruntime-node (as told)\n");
    return static_cast<int>(exit_at_start);
  }
  send(SidecarMessage::hello, 0, {{"sidecar", "fake-sidecar"}, {"onnxruntime", "none"}, {"node", "none"}});
  long inferences = 0;
  for (;;) {
    uint8_t header[kSidecarHeaderBytes];
    if (!read_exact(header, sizeof header)) return 0;
    const SidecarHeader h = decode_sidecar_header(header);
    std::string text(h.json_bytes, '\0');
    std::vector<uint8_t> data(h.data_bytes);
    if (!read_exact(text.data(), text.size()) || !read_exact(data.data(), data.size())) return 8;
    const auto type = static_cast<SidecarMessage>(h.type);
    if (type == SidecarMessage::load) {
      if (refuse_load) {
        send(SidecarMessage::error, h.sequence, {{"message", "Load model failed: protobuf parsing failed (as told)"}});
      } else {
        send(SidecarMessage::loaded, h.sequence, {{"inputs", inputs}, {"outputs", {output}}, {"load_ms", 1.0}});
      }
    } else if (type == SidecarMessage::infer) {
      if (inferences == crash_after) {
        std::fprintf(stderr, "fake sidecar: crashing at inference %ld (as told)\n", inferences);
        std::fflush(stderr);
        std::abort();
      }
      if (inferences == hang_after) std::this_thread::sleep_for(std::chrono::hours(1));
      if (inferences == garbage_after) {
        write_all("not a header, not at all", 24);
        std::this_thread::sleep_for(std::chrono::hours(1));
      }
      const int c = inferences == wrong_after ? classes + 1 : classes;
      std::vector<float> logits(static_cast<size_t>(c) * width * height, 0.0f);
      for (int v = 0; v < height; ++v) {
        for (int u = 0; u < width; ++u) logits[(static_cast<size_t>((u + v) % c) * height + v) * width + u] = 4.0f;
      }
      send(SidecarMessage::result, h.sequence,
           {{"outputs", {{{"name", output}, {"type", "float32"}, {"dims", {1, c, height, width}}, {"offset", 0},
                          {"bytes", logits.size() * sizeof(float)}}}},
            {"inference_ms", 0.5}},
           logits);
      ++inferences;
    } else if (type == SidecarMessage::shutdown) {
      send(SidecarMessage::bye, h.sequence, nlohmann::json::object());
      return 0;
    } else {
      send(SidecarMessage::error, h.sequence, {{"message", "unknown message"}});
    }
  }
}
