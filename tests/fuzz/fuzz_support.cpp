#include "fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <opencv2/core/utils/logger.hpp>

namespace semfuse::fuzz {
namespace fs = std::filesystem;

namespace {

// In memory where the machine has /dev/shm: the readers that take a path
// get a fresh file every input, and on a disk that costs 20 times the read.
fs::path make_scratch_dir() {
  std::error_code ec;
  const fs::path base = fs::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0
                            ? fs::path("/dev/shm")
                            : fs::temp_directory_path();
  const fs::path dir = base / ("semfuse-fuzz-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::atexit([] {
    std::error_code ec;
    fs::remove_all(scratch_dir(), ec);
  });
  return dir;
}

}  // namespace

const fs::path& scratch_dir() {
  static const fs::path dir = make_scratch_dir();
  return dir;
}

fs::path write_input(const std::string& name, const uint8_t* data, size_t size) {
  const fs::path path = scratch_dir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) finding("cannot write the scratch file " + path.string());
  return path;
}

fs::path write_input(const std::string& name, const std::string& text) {
  return write_input(name, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

void finding(const std::string& what) {
  std::fprintf(stderr, "semfuse fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

void check_refusal(const char* message, const std::string& name) {
  const std::string text = message ? message : "";
  if (text.empty()) finding("the reader refused the input with an empty message");
  if (!name.empty() && text.find(name) == std::string::npos) {
    finding("the reader's error does not name its input '" + name + "': " + text);
  }
}

void touch(const void* data, size_t size) {
  const auto* bytes = static_cast<const volatile uint8_t*>(data);
  uint8_t sum = 0;
  for (size_t i = 0; i < size; ++i) sum = static_cast<uint8_t>(sum + bytes[i]);
  static volatile uint8_t sink;
  sink = sum;
}

}  // namespace semfuse::fuzz

// libFuzzer calls this once before the first input: OpenCV decodes and
// converts on this thread only (the machine's cores are shared, and a
// thread pool started inside one input would look like a leak to it), and
// keeps its log of every refused image out of the fuzzer's output.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::setNumThreads(0);
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  semfuse::fuzz::scratch_dir();
  return 0;
}
