#include "host/segmenters/label_classes.h"

#include "host/scan/scan_source.h"

namespace semfuse::host {

LabelClassTable LabelClassTable::from_scannet_ids(const ScanNetLabelMap& map, const ClassSet& classes) {
  LabelClassTable t;
  t.table_.assign(65536, kUnknownId);
  t.table_[0] = kNoClass;
  for (const LabelMapEntry& e : map.entries()) {
    if (e.id == 0 || e.id > 65535) continue;
    const auto index = e.nyu40id == 0 ? std::nullopt : classes.index_of(e.nyu40id);
    t.table_[e.id] = index ? static_cast<int16_t>(*index) : kNoClass;
  }
  return t;
}

LabelClassTable LabelClassTable::from_class_ids(const ClassSet& classes) {
  LabelClassTable t;
  t.table_.assign(65536, kNoClass);
  for (size_t i = 0; i < classes.size(); ++i) {
    if (classes[i].id != 0) t.table_[classes[i].id] = static_cast<int16_t>(i);
  }
  return t;
}

std::vector<int16_t> LabelClassTable::classes_of(std::span<const uint16_t> ids, const std::string& source) const {
  std::vector<int16_t> out(ids.size());
  for (size_t p = 0; p < ids.size(); ++p) {
    const int16_t c = table_[ids[p]];
    if (c == kUnknownId) {
      throw ScanError(source + ": label id " + std::to_string(ids[p]) + " is not in the scan's label map");
    }
    out[p] = c;
  }
  return out;
}

}  // namespace semfuse::host
