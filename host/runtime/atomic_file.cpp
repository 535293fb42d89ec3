#include "host/runtime/atomic_file.h"

#include <stdexcept>

namespace semfuse::host {

AtomicFile::AtomicFile(std::filesystem::path path)
    : path_(std::move(path)), partial_(path_.string() + ".partial") {
  out_.open(partial_, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(path_.string() + ": cannot open for writing");
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(partial_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throw std::runtime_error(path_.string() + ": write failed (disk full?)");
  out_.close();
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  if (ec) throw std::runtime_error(path_.string() + ": cannot move into place: " + ec.message());
  committed_ = true;
}

std::filesystem::path AtomicFileSet::stage(const std::filesystem::path& path) {
  if (committed_) throw std::logic_error(path.string() + ": staged after the set was committed");
  paths_.push_back(path);
  return path.string() + ".partial";
}

void AtomicFileSet::commit() {
  // All present first, so a missing one leaves every target untouched.
  for (const std::filesystem::path& p : paths_) {
    if (!std::filesystem::is_regular_file(p.string() + ".partial")) {
      throw std::runtime_error(p.string() + ": was not written");
    }
  }
  for (const std::filesystem::path& p : paths_) {
    std::error_code ec;
    std::filesystem::rename(p.string() + ".partial", p, ec);
    if (ec) throw std::runtime_error(p.string() + ": cannot move into place: " + ec.message());
  }
  committed_ = true;
}

AtomicFileSet::~AtomicFileSet() {
  if (committed_) return;
  for (const std::filesystem::path& p : paths_) {
    std::error_code ec;
    std::filesystem::remove(p.string() + ".partial", ec);
  }
}

void write_file_atomically(const std::filesystem::path& path, const std::string& contents) {
  AtomicFile f(path);
  f.stream().write(contents.data(), static_cast<std::streamsize>(contents.size()));
  f.commit();
}

}  // namespace semfuse::host
