#pragma once
// From the ids a label image holds to positions in the run's ClassSet, for
// the sources built from label images: ground truth (ScanNet label ids,
// mapped through the scan's label map to nyu40) and argmax PNGs (ClassSet
// ids). Both are a 65,536-entry table built once, so a frame costs one
// lookup per pixel.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "host/scan/scannet_label_map.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {

class LabelClassTable {
 public:
  static constexpr int16_t kNoClass = -1;  // unannotated (id 0), or a class outside the set

  // ScanNet label ids (label-filt images): id -> nyu40 (the map) -> ClassSet
  // position. An id the map lacks is an error when a frame holds it.
  static LabelClassTable from_scannet_ids(const ScanNetLabelMap& map, const ClassSet& classes);
  // ClassSet ids directly (nyu40 ids for the built-in sets); any other id,
  // and 0, carries no class.
  static LabelClassTable from_class_ids(const ClassSet& classes);

  // The ClassSet position of every pixel, kNoClass where none. Throws
  // ScanError naming `source` for an id the label map lacks.
  std::vector<int16_t> classes_of(std::span<const uint16_t> ids, const std::string& source) const;

 private:
  static constexpr int16_t kUnknownId = -2;
  std::vector<int16_t> table_;  // indexed by label id
};

}  // namespace semfuse::host
