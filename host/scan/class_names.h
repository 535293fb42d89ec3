#pragma once
// The class sets ScanNet ground truth speaks in: the 40 NYUv2 classes (the
// nyu40id / nyu40class columns of scannetv2-labels.combined.tsv, the values a
// *_vh_clean_2.labels.ply holds per vertex) and the 20 of them ScanNet's 3D
// semantic benchmark scores, with the colour ScanNet's benchmark scripts paint
// each nyu40 id (util.py, create_color_palette).
//
// nyu40 id 0 means "unannotated" throughout: it has no name, is never a
// benchmark class, and is painted black.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

namespace semfuse::host {

inline constexpr uint16_t kNyu40ClassCount = 40;  // ids 1..40

struct Rgb8 {
  uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};

// The nyu40class spelling of id 1..40 (ScanNet's, so id 24 is
// "refridgerator"); throws std::out_of_range for any other id.
std::string_view nyu40_class_name(uint16_t nyu40_id);

// The id of a nyu40class name. Exact match, plus "refrigerator" for 24 since
// the benchmark scripts spell it that way; nullopt for anything else.
std::optional<uint16_t> nyu40_id_of(std::string_view name);

// ScanNet's palette colour of nyu40 id 0..40; throws std::out_of_range above 40.
Rgb8 nyu40_color(uint16_t nyu40_id);

// One of the 20 classes the ScanNet 3D semantic benchmark scores, named as
// the benchmark scripts name it (CLASS_LABELS in evaluate_semantic_label.py).
struct BenchmarkClass {
  uint16_t nyu40_id;
  std::string_view name;
  Rgb8 color;
};

inline constexpr size_t kScanNet20ClassCount = 20;

// The 20 classes in the benchmark's order (nyu40 ids 1 2 3 4 5 6 7 8 9 10 11
// 12 14 16 24 28 33 34 36 39).
const std::array<BenchmarkClass, kScanNet20ClassCount>& scannet20_classes();

// Position 0..19 of a class in scannet20_classes(), by nyu40 id or by name
// (the benchmark's spelling or the nyu40class one); nullopt when the class is
// not one of the 20.
std::optional<size_t> scannet20_index_of_nyu40(uint16_t nyu40_id);
std::optional<size_t> scannet20_index_of_name(std::string_view name);

}  // namespace semfuse::host
