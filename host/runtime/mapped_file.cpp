#include "host/runtime/mapped_file.h"

#include <cstdint>
#include <utility>

#if __has_include(<sys/mman.h>) && __has_include(<unistd.h>)
#define SEMFUSE_HAS_MMAP 1
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

namespace semfuse::host {

std::optional<MappedFile> MappedFile::map(const std::filesystem::path& path) {
#if defined(SEMFUSE_HAS_MMAP)
  // Looked at before opening: opening a named pipe waits for a writer, and
  // closing it again would lose what the writer sends.
  auto mappable = [](const struct stat& st) {
    // A size that does not fit size_t cannot be mapped whole (32-bit systems).
    return S_ISREG(st.st_mode) && st.st_size > 0 && static_cast<uintmax_t>(st.st_size) <= SIZE_MAX;
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !mappable(st)) return std::nullopt;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  void* data = MAP_FAILED;
  // fstat again: the path may name another file by now.
  if (::fstat(fd, &st) == 0 && mappable(st)) {
    int flags = MAP_PRIVATE;
#if defined(MAP_POPULATE)
    // Every byte is read once: mapping all the pages now costs less than a
    // fault for each group of them later.
    flags |= MAP_POPULATE;
#endif
    data = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ, flags, fd, 0);
  }
  ::close(fd);  // the mapping keeps the file
  if (data == MAP_FAILED) return std::nullopt;
  return MappedFile(static_cast<const char*>(data), static_cast<size_t>(st.st_size));
#else
  (void)path;
  return std::nullopt;
#endif
}

MappedFile::MappedFile(MappedFile&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), size_(std::exchange(other.size_, 0)) {}

MappedFile& MappedFile::operator=(MappedFile&& other) noexcept {
  if (this != &other) {
    unmap();
    data_ = std::exchange(other.data_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

MappedFile::~MappedFile() { unmap(); }

void MappedFile::unmap() {
#if defined(SEMFUSE_HAS_MMAP)
  if (data_) ::munmap(const_cast<char*>(data_), size_);
#endif
  data_ = nullptr;
  size_ = 0;
}

}  // namespace semfuse::host
