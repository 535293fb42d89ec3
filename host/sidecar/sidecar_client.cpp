#include "host/sidecar/sidecar_client.h"

#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "engine/util/stopwatch.h"

namespace semfuse::host {

namespace fs = std::filesystem;

namespace {

std::string seconds_text(std::chrono::milliseconds ms) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", ms.count() / 1000.0);
  return text;
}

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

std::string join(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) s += (s.empty() ? "" : " ") + a;
  return s;
}

}  // namespace

std::vector<std::string> default_sidecar_command() {
  if (const char* whole = std::getenv("SEMFUSE_SIDECAR"); whole && *whole) {
    std::vector<std::string> command;
    std::string word;
    for (const char* c = whole;; ++c) {
      if (*c == ' ' || *c == '\0') {
        if (!word.empty()) command.push_back(word);
        word.clear();
        if (*c == '\0') break;
      } else {
        word += *c;
      }
    }
    if (!command.empty()) return command;
  }
  const char* node = std::getenv("SEMFUSE_NODE");
  std::vector<std::string> command{node && *node ? node : "node"};
  if (const char* script = std::getenv("SEMFUSE_SIDECAR_SCRIPT"); script && *script) {
    command.push_back(script);
    return command;
  }
  std::vector<fs::path> candidates;
#ifdef SEMFUSE_SOURCE_DIR
  candidates.push_back(fs::path(SEMFUSE_SOURCE_DIR) / "tools/sidecar/sidecar.mjs");
#endif
  const fs::path exe = executable_dir();
  if (!exe.empty()) {
    candidates.push_back(exe / "../tools/sidecar/sidecar.mjs");
    candidates.push_back(exe / "../share/semfuse/sidecar/sidecar.mjs");
  }
  std::error_code ec;
  for (const fs::path& c : candidates) {
    if (fs::is_regular_file(c, ec)) {
      command.push_back(fs::weakly_canonical(c, ec).string());
      return command;
    }
  }
  // Not found: the first candidate, so the error names where it was looked for.
  command.push_back(candidates.empty() ? "tools/sidecar/sidecar.mjs" : candidates.front().string());
  return command;
}

const TensorView* SidecarInferResult::find(const std::string& name) const {
  for (const TensorView& t : outputs) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

SidecarClient::SidecarClient(SidecarOptions options) : options_(std::move(options)) {
  if (options_.command.empty()) options_.command = default_sidecar_command();
  if (options_.threads > 0) {
    options_.command.push_back("--threads");
    options_.command.push_back(std::to_string(options_.threads));
  }
  command_text_ = join(options_.command);
  try {
    child_ = std::make_unique<ChildProcess>(options_.command);
  } catch (const ChildProcessError& e) {
    throw SidecarError("cannot start the ONNX sidecar (" + command_text_ + "): " + e.what() +
                       (e.kind() == ChildProcessError::Kind::start
                            ? "; install Node.js (scripts/install-deps.sh) or set SEMFUSE_NODE"
                            : ""));
  }
  const Answer hello = receive(std::chrono::steady_clock::now() + options_.start_timeout, options_.start_timeout, "its hello");
  if (hello.header.type != static_cast<uint16_t>(SidecarMessage::hello)) {
    fail("began with a " + sidecar_message_name(hello.header.type) + " message instead of hello" +
         (hello.json.contains("message") ? ": " + hello.json["message"].dump() : ""));
  }
  description_ = hello.json.value("sidecar", std::string("sidecar")) + " (onnxruntime " +
                 hello.json.value("onnxruntime", std::string("?")) + ", node " +
                 hello.json.value("node", std::string("?")) + "), pid " + std::to_string(child_->pid());
}

SidecarClient::~SidecarClient() { shutdown(); }

void SidecarClient::fail(const std::string& what) {
  std::string message = "the ONNX sidecar (" + command_text_ + ") " + what;
  if (child_) {
    const std::string ended = child_->exited() ? child_->stop(std::chrono::milliseconds(0))
                                               : child_->stop(std::chrono::milliseconds(300));
    message += "; it " + ended;
    const std::string tail = child_->stderr_tail();
    if (!tail.empty()) {
      // The last lines are where a crash says why.
      std::string last = tail;
      size_t lines = 0, at = last.size();
      while (at > 0 && lines < 6) {
        at = last.rfind('\n', at - 1);
        if (at == std::string::npos) {
          at = 0;
          break;
        }
        ++lines;
      }
      last = last.substr(at == 0 ? 0 : at + 1);
      for (char& c : last) {
        if (c == '\n') c = ' ';
      }
      message += "; its stderr: " + last;
    }
    child_.reset();
  }
  failure_ = message;
  throw SidecarError(message);
}

void SidecarClient::send(SidecarMessage type, const nlohmann::json& json, const std::vector<TensorView>& tensors,
                         Deadline deadline) {
  nlohmann::json body = json;
  uint64_t data_bytes = 0;
  if (!tensors.empty()) {
    nlohmann::json list = nlohmann::json::array();
    for (const TensorView& t : tensors) {
      list.push_back({{"name", t.name}, {"type", tensor_type_name(t.type)}, {"dims", t.dims},
                      {"offset", data_bytes}, {"bytes", t.bytes}});
      data_bytes += (t.bytes + 7) / 8 * 8;
    }
    body["inputs"] = list;
  }
  const std::string text = body.dump();
  SidecarHeader h;
  h.type = static_cast<uint16_t>(type);
  h.sequence = ++sequence_;
  h.json_bytes = static_cast<uint32_t>(text.size());
  h.data_bytes = data_bytes;
  const auto header = encode_sidecar_header(h);
  static const uint8_t zeros[8] = {};
  child_->write_all(header.data(), header.size(), deadline);
  child_->write_all(text.data(), text.size(), deadline);
  for (const TensorView& t : tensors) {
    child_->write_all(t.data, t.bytes, deadline);
    if (t.bytes % 8) child_->write_all(zeros, 8 - t.bytes % 8, deadline);
  }
}

SidecarClient::Answer SidecarClient::receive(Deadline deadline, std::chrono::milliseconds limit,
                                             const char* waiting_for) {
  Answer a;
  uint8_t header[kSidecarHeaderBytes];
  std::string text;
  try {
    child_->read_exact(header, sizeof header, deadline);
    a.header = decode_sidecar_header(header);
    text.resize(a.header.json_bytes);
    child_->read_exact(text.data(), text.size(), deadline);
    const size_t words = (a.header.data_bytes + 7) / 8;
    if (receive_buffer_.size() < words) receive_buffer_.resize(words);
    child_->read_exact(receive_buffer_.data(), a.header.data_bytes, deadline);
  } catch (const ChildProcessError& e) {
    if (e.kind() == ChildProcessError::Kind::timeout) {
      fail("did not send " + std::string(waiting_for) + " within " + seconds_text(limit));
    }
    fail(std::string("stopped before ") + waiting_for + " (" + e.what() + ")");
  } catch (const SidecarProtocolError& e) {
    fail(std::string("sent a malformed message while we waited for ") + waiting_for + ": " + e.what());
  }
  try {
    a.json = text.empty() ? nlohmann::json::object() : nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("sent malformed JSON while we waited for ") + waiting_for + ": " + e.what());
  }
  if (!a.json.is_object()) fail(std::string("sent JSON that is not an object while we waited for ") + waiting_for);
  return a;
}

SidecarClient::Answer SidecarClient::request(SidecarMessage type, const nlohmann::json& json,
                                             const std::vector<TensorView>& tensors, SidecarMessage expected,
                                             std::chrono::milliseconds timeout, const char* what) {
  if (!child_) {
    throw SidecarError(failure_.empty() ? "the ONNX sidecar is not running" : "the ONNX sidecar failed earlier: " + failure_);
  }
  const Deadline deadline = std::chrono::steady_clock::now() + timeout;
  try {
    send(type, json, tensors, deadline);
  } catch (const ChildProcessError& e) {
    if (e.kind() == ChildProcessError::Kind::timeout) {
      fail(std::string("did not take the ") + what + " request within " + seconds_text(timeout));
    }
    fail(std::string("stopped before the ") + what + " request was sent (" + e.what() + ")");
  }
  std::string waiting = std::string("the answer to ") + what;
  const Answer a = receive(deadline, timeout, waiting.c_str());
  if (a.header.sequence != sequence_) {
    fail("answered request " + std::to_string(a.header.sequence) + " while we waited for " +
         std::to_string(sequence_) + " (" + what + ")");
  }
  if (a.header.type == static_cast<uint16_t>(SidecarMessage::error)) {
    const std::string message = a.json.value("message", std::string("(no message)"));
    if (a.json.value("fatal", false)) fail("gave up: " + message);
    throw SidecarError("the ONNX sidecar could not " + std::string(what) + ": " + message);
  }
  if (a.header.type != static_cast<uint16_t>(expected)) {
    fail("answered " + std::string(what) + " with a " + sidecar_message_name(a.header.type) + " message");
  }
  return a;
}

SidecarModelInfo SidecarClient::load(const fs::path& model) {
  const Answer a = request(SidecarMessage::load, {{"model", fs::absolute(model).string()}}, {},
                           SidecarMessage::loaded, options_.load_timeout, "load the model");
  SidecarModelInfo info;
  try {
    info.inputs = a.json.at("inputs").get<std::vector<std::string>>();
    info.outputs = a.json.at("outputs").get<std::vector<std::string>>();
    info.load_ms = a.json.value("load_ms", 0.0);
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("answered load without its input and output names: ") + e.what());
  }
  return info;
}

const SidecarInferResult& SidecarClient::infer(const std::vector<TensorView>& inputs) {
  const engine::Stopwatch clock;
  const Answer a = request(SidecarMessage::infer, nlohmann::json::object(), inputs, SidecarMessage::result,
                           options_.infer_timeout, "run the model");
  result_ = SidecarInferResult{};
  result_.round_trip_ms = clock.elapsed_ms();
  try {
    result_.inference_ms = a.json.value("inference_ms", 0.0);
    const auto* data = reinterpret_cast<const uint8_t*>(receive_buffer_.data());
    result_.outputs = decode_sidecar_tensors(a.json.at("outputs"), data, a.header.data_bytes);
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("answered an inference with malformed output descriptions: ") + e.what());
  } catch (const SidecarProtocolError& e) {
    fail(std::string("answered an inference with ") + e.what());
  }
  return result_;
}

void SidecarClient::shutdown() {
  if (!child_) return;
  try {
    const Deadline deadline = std::chrono::steady_clock::now() + options_.stop_timeout;
    send(SidecarMessage::shutdown, nlohmann::json::object(), {}, deadline);
    uint8_t header[kSidecarHeaderBytes];
    child_->read_exact(header, sizeof header, deadline);  // its bye; the rest does not matter
  } catch (...) {
    // Already gone or not answering: stop() below ends it either way.
  }
  child_->stop(options_.stop_timeout);
  child_.reset();
}

}  // namespace semfuse::host
