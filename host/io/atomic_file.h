#pragma once
// Writing outputs so that a crash or Ctrl-C never leaves a half-written file
// that looks complete: write to "<path>.partial", then rename over <path>.

#include <filesystem>
#include <fstream>
#include <string>

namespace semfuse::host {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();  // removes the partial file unless commit() ran
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  // Flushes, closes and renames into place; throws on any I/O error.
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path partial_;
  std::ofstream out_;
  bool committed_ = false;
};

// Whole-file convenience wrapper.
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace semfuse::host
