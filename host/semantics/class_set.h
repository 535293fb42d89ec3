#pragma once
// The classes a run labels: which NYU40 ids the per-voxel confidences
// stand for, in which order, with names and display colours. The class
// count is a run-time value (1 .. kMaxClasses): the GPU stages take it as a
// specialisation constant, nothing is sized at compile time.
//
// Sets: the 20 ScanNet benchmark classes (the default), all 40 NYU40
// classes, or a user file with one class per line: `id name r g b`
// (id an NYU40 id 1..40 or any id below 65536, name without spaces, colour
// 0..255; '#' starts a comment).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace semfuse::host {

struct ClassInfo {
  uint16_t id = 0;  // the label written to outputs (an NYU40 id for the built-in sets)
  std::string name;
  std::array<uint8_t, 3> color{0, 0, 0};
};

class ClassSet {
 public:
  static constexpr size_t kMaxClasses = 64;

  static ClassSet scannet20();
  static ClassSet nyu40();
  // Throws ScanError naming the file and line.
  static ClassSet from_file(const std::filesystem::path& path);
  // "scannet20", "nyu40", or a file path.
  static ClassSet parse(const std::string& spec);

  // Throws std::invalid_argument for an empty set, more than kMaxClasses,
  // or a repeated id.
  explicit ClassSet(std::string name, std::vector<ClassInfo> classes);

  const std::string& name() const { return name_; }
  size_t size() const { return classes_.size(); }
  const ClassInfo& operator[](size_t i) const { return classes_[i]; }
  const std::vector<ClassInfo>& classes() const { return classes_; }
  // Position of label `id` in the set, if it is one of its classes.
  std::optional<size_t> index_of(uint16_t id) const;

 private:
  std::string name_;
  std::vector<ClassInfo> classes_;
};

}  // namespace semfuse::host
