#pragma once
// The host's end of the ONNX sidecar (tools/sidecar/sidecar.mjs): starts the
// process, checks its hello, loads a model, runs inference on named tensors
// and shuts it down, all over the framed protocol of protocol.h with a
// deadline on every answer. Any failure (the program cannot start, it dies,
// it does not answer in time, it says something malformed) throws
// SidecarError with what happened, how the process ended and the tail of
// its stderr; after such a failure the process is stopped and reaped and
// every later call throws. An error *message* from the sidecar (a model it
// cannot load, an inference that fails) also throws, but leaves it usable.

#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/sidecar/child_process.h"
#include "host/sidecar/protocol.h"

namespace semfuse::host {

class SidecarError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SidecarOptions {
  // The program and its arguments; empty: default_sidecar_command().
  std::vector<std::string> command;
  std::chrono::milliseconds start_timeout{20000};   // until its hello
  std::chrono::milliseconds load_timeout{120000};   // loading a model
  std::chrono::milliseconds infer_timeout{60000};   // one inference
  std::chrono::milliseconds stop_timeout{2000};     // to exit after shutdown, before SIGTERM
  int threads = 0;                                  // ONNX Runtime intra-op threads; 0: its default
};

// $SEMFUSE_SIDECAR (a whole command line, split at spaces), else
// `node <sidecar.mjs>`: node from $SEMFUSE_NODE or PATH; the script from
// $SEMFUSE_SIDECAR_SCRIPT, else tools/sidecar/sidecar.mjs of the source tree
// this binary was built from, else beside the executable
// (../tools/sidecar/sidecar.mjs, ../share/semfuse/sidecar/sidecar.mjs).
std::vector<std::string> default_sidecar_command();

struct SidecarModelInfo {
  std::vector<std::string> inputs, outputs;  // the graph's input and output names
  double load_ms = 0.0;
};

// One inference's answer: views into the client's receive buffer, valid
// until the next call.
struct SidecarInferResult {
  std::vector<TensorView> outputs;
  double inference_ms = 0.0;   // session.run inside the sidecar
  double round_trip_ms = 0.0;  // request written to answer read, as the host saw it
  // round trip minus inference: pipes, framing, the sidecar's own copies
  double ipc_ms() const { return round_trip_ms > inference_ms ? round_trip_ms - inference_ms : 0.0; }
  const TensorView* find(const std::string& name) const;
};

class SidecarClient {
 public:
  explicit SidecarClient(SidecarOptions options = {});
  ~SidecarClient();
  SidecarClient(const SidecarClient&) = delete;
  SidecarClient& operator=(const SidecarClient&) = delete;

  SidecarModelInfo load(const std::filesystem::path& model);
  const SidecarInferResult& infer(const std::vector<TensorView>& inputs);
  // Asks it to exit, waits for it (SIGTERM, then SIGKILL past the grace)
  // and reaps it. Idempotent; never throws.
  void shutdown();

  // "semfuse-onnx-sidecar (onnxruntime 1.20.1, node v18.19.0), pid N"
  const std::string& description() const { return description_; }
  bool running() const { return child_ != nullptr; }

 private:
  struct Answer {
    SidecarHeader header;
    nlohmann::json json;
  };
  void send(SidecarMessage type, const nlohmann::json& json, const std::vector<TensorView>& tensors,
            Deadline deadline);
  Answer receive(Deadline deadline, std::chrono::milliseconds limit, const char* waiting_for);
  Answer request(SidecarMessage type, const nlohmann::json& json, const std::vector<TensorView>& tensors,
                 SidecarMessage expected, std::chrono::milliseconds timeout, const char* what);
  [[noreturn]] void fail(const std::string& what);

  SidecarOptions options_;
  std::unique_ptr<ChildProcess> child_;
  std::string command_text_, description_, failure_;
  uint32_t sequence_ = 0;
  std::vector<uint64_t> receive_buffer_;  // uint64_t: 8-byte aligned tensor views
  SidecarInferResult result_;
};

}  // namespace semfuse::host
