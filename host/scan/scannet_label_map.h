#pragma once
// ScanNet's label map, scannetv2-labels.combined.tsv: one row per raw
// annotation category, tab separated, with a header row. Two of its columns
// matter to ground truth: `raw_category` (the "label" of an aggregation.json
// segment group) and `id` (the ScanNet label id that label-filt images hold),
// each mapped to `nyu40id`. Columns are found by header name, as ScanNet's
// own scripts (csv.DictReader) find them, so extra or reordered columns are
// fine; the other columns are kept as text so a file round-trips.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

namespace semfuse::host {

inline constexpr const char* kScanNetLabelMapName = "scannetv2-labels.combined.tsv";

struct LabelMapEntry {
  uint32_t id = 0;           // ScanNet label id (column `id`)
  std::string raw_category;  // as aggregation.json spells it
  std::string category;
  uint32_t count = 0;
  uint16_t nyu40id = 0;      // 0..40, 0 = unannotated
  std::string nyu40class;    // written from the nyu40 table when empty
  // Every other column of the file (eigen13id, mpcat40, wnsynsetid, ...), by
  // header name, in the file's order.
  std::vector<std::pair<std::string, std::string>> other_columns;
};

class ScanNetLabelMap {
 public:
  ScanNetLabelMap() = default;
  // Throws std::invalid_argument on a repeated id, a raw category mapped to
  // two nyu40 ids, or an nyu40 id above 40.
  explicit ScanNetLabelMap(std::vector<LabelMapEntry> entries);

  const std::vector<LabelMapEntry>& entries() const { return entries_; }
  std::optional<uint16_t> nyu40_of_raw_category(std::string_view raw_category) const;
  std::optional<uint16_t> nyu40_of_label_id(uint32_t label_id) const;

 private:
  friend ScanNetLabelMap read_scannet_label_map(const std::filesystem::path& path);
  // Adds one entry; returns what is wrong with it, or an empty string.
  std::string add(LabelMapEntry entry);

  std::vector<LabelMapEntry> entries_;
  std::unordered_map<std::string, uint16_t> by_raw_category_;
  std::unordered_map<uint32_t, uint16_t> by_label_id_;
};

// Reads a label map tsv; throws ScanError naming the file (and line) on a
// missing column, a malformed number, a repeated id or a conflicting row.
ScanNetLabelMap read_scannet_label_map(const std::filesystem::path& path);

// Writes ScanNet's 17 columns in ScanNet's order, then any other columns the
// entries carry. Atomic (temporary name, then rename). Throws
// std::invalid_argument for a field holding a tab or a line break.
void write_scannet_label_map(const std::filesystem::path& path, const ScanNetLabelMap& map);

// Maps a label-filt image (ScanNet label ids) to nyu40 ids; 0 (no label)
// stays 0. `source` names the image in errors: an id the map lacks is a
// ScanError.
std::vector<uint16_t> label_image_to_nyu40(const ScanNetLabelMap& map, std::span<const uint16_t> label_ids,
                                           const std::string& source);

}  // namespace semfuse::host
