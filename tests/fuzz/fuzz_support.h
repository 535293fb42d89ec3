#pragma once
// What every harness shares: a scratch folder for readers that take a path,
// and the rule that tells a finding from a clean refusal. A reader's
// documented failure (its exception type, with a message that names the
// file) is a normal outcome of a fuzz input; any other exception is a
// finding, reported and aborted on, so that libFuzzer keeps the input. So
// are crashes, sanitizer reports, leaks and timeouts, which libFuzzer and
// the sanitizers catch themselves.

#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <string>

namespace semfuse::fuzz {

// This process's scratch folder (in /dev/shm, else under $TMPDIR; removed
// at exit).
const std::filesystem::path& scratch_dir();

// Writes `size` bytes to scratch_dir()/name (replacing it) and returns its path.
std::filesystem::path write_input(const std::string& name, const uint8_t* data, size_t size);
std::filesystem::path write_input(const std::string& name, const std::string& text);

// Prints "semfuse fuzz finding: <what>" and aborts.
[[noreturn]] void finding(const std::string& what);

// A documented refusal: a message, naming `name` when it is not empty.
void check_refusal(const char* message, const std::string& name);

// Runs read(). An exception of type Error is the reader's documented way
// to refuse its input and must carry a message naming `name` (the file, or
// whatever the reader was told to call its input); anything else thrown is
// a finding.
template <typename Error, typename Read>
void expect_clean(const std::string& name, Read&& read) {
  try {
    read();
  } catch (const Error& e) {
    check_refusal(e.what(), name);
  } catch (const std::exception& e) {
    finding(std::string("unexpected exception (not the reader's documented error): ") + e.what());
  } catch (...) {
    finding("an exception that is not a std::exception");
  }
}

// Reads every byte of [data, data + size), so that a view the reader
// handed back which points outside its buffer is an AddressSanitizer report.
void touch(const void* data, size_t size);

}  // namespace semfuse::fuzz
