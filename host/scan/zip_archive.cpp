#include "host/scan/zip_archive.h"

#include <unzip.h>

#include <algorithm>
#include <memory>

#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

// A member larger than this is not a label image; refuse before allocating.
constexpr uint64_t kMaxMemberBytes = uint64_t(1) << 30;

struct UnzCloser {
  void operator()(void* f) const { unzClose(f); }
};
using UnzHandle = std::unique_ptr<void, UnzCloser>;

UnzHandle open_zip(const std::filesystem::path& path) {
  UnzHandle zip(unzOpen64(path.string().c_str()));
  if (!zip) throw ScanError(path.string() + ": not a readable zip archive (missing, truncated or corrupt)");
  return zip;
}

}  // namespace

ZipArchive::ZipArchive(std::filesystem::path path) : path_(std::move(path)) {
  const UnzHandle zip = open_zip(path_);
  const std::string where = path_.string() + ": ";
  int rc = unzGoToFirstFile(zip.get());
  while (rc == UNZ_OK) {
    unz_file_info64 info{};
    char name[1024];
    if (unzGetCurrentFileInfo64(zip.get(), &info, name, sizeof name, nullptr, 0, nullptr, 0) != UNZ_OK) {
      throw ScanError(where + "corrupt central directory");
    }
    unz64_file_pos pos{};
    if (unzGetFilePos64(zip.get(), &pos) != UNZ_OK) throw ScanError(where + "corrupt central directory");
    entries_[name] = Entry{pos.pos_in_zip_directory, pos.num_of_file, info.uncompressed_size};
    rc = unzGoToNextFile(zip.get());
  }
  if (rc != UNZ_END_OF_LIST_OF_FILE) throw ScanError(where + "corrupt central directory");
}

std::vector<std::string> ZipArchive::names() const {
  std::vector<std::string> out;
  for (const auto& [name, entry] : entries_) out.push_back(name);
  return out;
}

std::vector<uint8_t> ZipArchive::read(const std::string& name) const {
  const std::string where = path_.string() + ": " + name + ": ";
  const auto it = entries_.find(name);
  if (it == entries_.end()) throw ScanError(where + "no such member in the archive");
  if (it->second.size > kMaxMemberBytes) {
    throw ScanError(where + "member of " + std::to_string(it->second.size) + " bytes is too large");
  }
  const UnzHandle zip = open_zip(path_);
  unz64_file_pos pos{it->second.directory_offset, it->second.file_number};
  if (unzGoToFilePos64(zip.get(), &pos) != UNZ_OK || unzOpenCurrentFile(zip.get()) != UNZ_OK) {
    throw ScanError(where + "cannot open the member (corrupt archive)");
  }
  std::vector<uint8_t> bytes(it->second.size);
  uint64_t done = 0;
  while (done < bytes.size()) {
    const unsigned chunk = static_cast<unsigned>(std::min<uint64_t>(bytes.size() - done, 1u << 20));
    const int got = unzReadCurrentFile(zip.get(), bytes.data() + done, chunk);
    if (got <= 0) {
      unzCloseCurrentFile(zip.get());
      throw ScanError(where + "corrupt compressed data");
    }
    done += static_cast<uint64_t>(got);
  }
  // Closing checks the CRC once the whole member has been read.
  if (unzCloseCurrentFile(zip.get()) != UNZ_OK) throw ScanError(where + "corrupt member (CRC mismatch)");
  return bytes;
}

}  // namespace semfuse::host
