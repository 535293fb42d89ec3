#include "host/scan/class_names.h"

#include <stdexcept>
#include <string>

namespace semfuse::host {
namespace {

// Index = nyu40 id; entry 0 (unannotated) has no name.
constexpr std::array<std::string_view, kNyu40ClassCount + 1> kNyu40Names = {
    "",              "wall",           "floor",          "cabinet",        "bed",
    "chair",         "sofa",           "table",          "door",           "window",
    "bookshelf",     "picture",        "counter",        "blinds",         "desk",
    "shelves",       "curtain",        "dresser",        "pillow",         "mirror",
    "floor mat",     "clothes",        "ceiling",        "books",          "refridgerator",
    "television",    "paper",          "towel",          "shower curtain", "box",
    "whiteboard",    "person",         "night stand",    "toilet",         "sink",
    "lamp",          "bathtub",        "bag",            "otherstructure", "otherfurniture",
    "otherprop",
};

// ScanNet's nyu40 palette, index = nyu40 id. The 20 benchmark classes keep
// these colours in every ScanNet visualisation, so labels.ply files written
// here look like ScanNet's own.
constexpr std::array<Rgb8, kNyu40ClassCount + 1> kNyu40Colors = {{
    {0, 0, 0},        // 0 unannotated
    {174, 199, 232},  // 1 wall
    {152, 223, 138},  // 2 floor
    {31, 119, 180},   // 3 cabinet
    {255, 187, 120},  // 4 bed
    {188, 189, 34},   // 5 chair
    {140, 86, 75},    // 6 sofa
    {255, 152, 150},  // 7 table
    {214, 39, 40},    // 8 door
    {197, 176, 213},  // 9 window
    {148, 103, 189},  // 10 bookshelf
    {196, 156, 148},  // 11 picture
    {23, 190, 207},   // 12 counter
    {178, 76, 76},    // 13 blinds
    {247, 182, 210},  // 14 desk
    {66, 188, 102},   // 15 shelves
    {219, 219, 141},  // 16 curtain
    {140, 57, 197},   // 17 dresser
    {202, 185, 52},   // 18 pillow
    {51, 176, 203},   // 19 mirror
    {200, 54, 131},   // 20 floor mat
    {92, 193, 61},    // 21 clothes
    {78, 71, 183},    // 22 ceiling
    {172, 114, 82},   // 23 books
    {255, 127, 14},   // 24 refrigerator
    {91, 163, 138},   // 25 television
    {153, 98, 156},   // 26 paper
    {140, 153, 101},  // 27 towel
    {158, 218, 229},  // 28 shower curtain
    {100, 125, 154},  // 29 box
    {178, 127, 135},  // 30 whiteboard
    {120, 185, 128},  // 31 person
    {146, 111, 194},  // 32 night stand
    {44, 160, 44},    // 33 toilet
    {112, 128, 144},  // 34 sink
    {96, 207, 209},   // 35 lamp
    {227, 119, 194},  // 36 bathtub
    {213, 92, 176},   // 37 bag
    {94, 106, 211},   // 38 otherstructure
    {82, 84, 163},    // 39 otherfurniture
    {100, 85, 144},   // 40 otherprop
}};

constexpr std::array<uint16_t, kScanNet20ClassCount> kBenchmarkIds = {1,  2,  3,  4,  5,  6,  7,  8,  9,  10,
                                                                      11, 12, 14, 16, 24, 28, 33, 34, 36, 39};

// The benchmark scripts' names differ from nyu40class only in spelling
// "refrigerator" correctly.
std::string_view benchmark_name(uint16_t id) { return id == 24 ? "refrigerator" : kNyu40Names[id]; }

std::array<BenchmarkClass, kScanNet20ClassCount> make_benchmark_classes() {
  std::array<BenchmarkClass, kScanNet20ClassCount> out{};
  for (size_t i = 0; i < kBenchmarkIds.size(); ++i) {
    const uint16_t id = kBenchmarkIds[i];
    out[i] = BenchmarkClass{id, benchmark_name(id), kNyu40Colors[id]};
  }
  return out;
}

}  // namespace

std::string_view nyu40_class_name(uint16_t nyu40_id) {
  if (nyu40_id == 0 || nyu40_id > kNyu40ClassCount) {
    throw std::out_of_range("nyu40 id " + std::to_string(nyu40_id) + " is not a class (expected 1..40)");
  }
  return kNyu40Names[nyu40_id];
}

std::optional<uint16_t> nyu40_id_of(std::string_view name) {
  if (name == "refrigerator") return 24;
  for (uint16_t id = 1; id <= kNyu40ClassCount; ++id) {
    if (kNyu40Names[id] == name) return id;
  }
  return std::nullopt;
}

Rgb8 nyu40_color(uint16_t nyu40_id) {
  if (nyu40_id > kNyu40ClassCount) {
    throw std::out_of_range("nyu40 id " + std::to_string(nyu40_id) + " has no colour (expected 0..40)");
  }
  return kNyu40Colors[nyu40_id];
}

const std::array<BenchmarkClass, kScanNet20ClassCount>& scannet20_classes() {
  static const std::array<BenchmarkClass, kScanNet20ClassCount> classes = make_benchmark_classes();
  return classes;
}

std::optional<size_t> scannet20_index_of_nyu40(uint16_t nyu40_id) {
  for (size_t i = 0; i < kBenchmarkIds.size(); ++i) {
    if (kBenchmarkIds[i] == nyu40_id) return i;
  }
  return std::nullopt;
}

std::optional<size_t> scannet20_index_of_name(std::string_view name) {
  const std::optional<uint16_t> id = nyu40_id_of(name);
  return id ? scannet20_index_of_nyu40(*id) : std::nullopt;
}

}  // namespace semfuse::host
