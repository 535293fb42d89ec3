#pragma once
// Read-only access to the members of a zip archive (minizip), for the 2-D
// label archives ScanNet ships (<scene>_2d-label-filt.zip). The central
// directory is read once at open; each read() opens its own handle and goes
// straight to the member, so reads from several threads never share state.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace semfuse::host {

class ZipArchive {
 public:
  // Throws ScanError when `path` is not a readable zip archive.
  explicit ZipArchive(std::filesystem::path path);

  const std::filesystem::path& path() const { return path_; }
  std::vector<std::string> names() const;
  bool contains(const std::string& name) const { return entries_.count(name) != 0; }
  // The member's uncompressed bytes; throws ScanError (naming archive and
  // member) when it is missing or corrupt (bad deflate data or CRC).
  std::vector<uint8_t> read(const std::string& name) const;

 private:
  struct Entry {
    uint64_t directory_offset = 0, file_number = 0;  // minizip's unz64_file_pos
    uint64_t size = 0;
  };
  std::filesystem::path path_;
  std::map<std::string, Entry> entries_;
};

}  // namespace semfuse::host
