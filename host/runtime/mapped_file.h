#pragma once
// A regular file's bytes mapped read-only into memory, for readers that walk
// a whole file once. Reading a file into a buffer of its own faults in fresh
// pages, which costs 12-14 us a page on the machines semfuse is benchmarked
// on: 85 ms for a 25 MB mesh.ply against 2 ms to map the same bytes from the
// page cache (docs/benchmarks.md). Anything that cannot be mapped (a pipe, a
// device, an empty file, a system without mmap) is left to the caller to
// read another way.
//
// A mapping shows the file as it is: a file truncated by another process
// while it is mapped, or a disk that fails to read, faults on access
// (SIGBUS) where a stream would report an error. semfuse's writers replace
// files by renaming (host/runtime/atomic_file.h), which leaves a mapped file
// whole.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string_view>

namespace semfuse::host {

class MappedFile {
 public:
  // `path` mapped whole, or nullopt where it is not a non-empty regular file
  // that can be opened and mapped.
  static std::optional<MappedFile> map(const std::filesystem::path& path);

  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  ~MappedFile();

  std::string_view bytes() const { return {data_, size_}; }

 private:
  MappedFile(const char* data, size_t size) : data_(data), size_(size) {}
  void unmap();

  const char* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace semfuse::host
