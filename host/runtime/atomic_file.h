#pragma once
// Writing outputs so that a crash or Ctrl-C never leaves a half-written file
// that looks complete: write to "<path>.partial", then rename over <path>.

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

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

// Several outputs that should appear together (mesh.ply, mesh.glb, ...):
// each is written whole to its staging name, "<path>.partial", by any writer
// (which may itself write atomically to that name), and commit() renames them
// all into place once every one is complete. If anything throws before
// commit(), the destructor removes the staged files and the targets keep
// whatever they held before.
class AtomicFileSet {
 public:
  AtomicFileSet() = default;
  ~AtomicFileSet();
  AtomicFileSet(const AtomicFileSet&) = delete;
  AtomicFileSet& operator=(const AtomicFileSet&) = delete;

  // The name to write `path`'s contents to.
  std::filesystem::path stage(const std::filesystem::path& path);
  // Renames every staged file into place, in staging order; throws naming
  // the file when a staged file is missing or cannot be moved.
  void commit();

 private:
  std::vector<std::filesystem::path> paths_;
  bool committed_ = false;
};

// Whole-file convenience wrapper.
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace semfuse::host
