#include "host/semantics/class_set.h"

#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "host/scan/class_names.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {

ClassSet::ClassSet(std::string name, std::vector<ClassInfo> classes) : name_(std::move(name)), classes_(std::move(classes)) {
  if (classes_.empty()) throw std::invalid_argument("class set '" + name_ + "' is empty");
  if (classes_.size() > kMaxClasses) {
    throw std::invalid_argument("class set '" + name_ + "' has " + std::to_string(classes_.size()) +
                                " classes; at most " + std::to_string(kMaxClasses) + " are supported");
  }
  std::set<uint16_t> seen;
  for (const ClassInfo& c : classes_) {
    if (!seen.insert(c.id).second) {
      throw std::invalid_argument("class set '" + name_ + "' lists id " + std::to_string(c.id) + " twice");
    }
  }
}

ClassSet ClassSet::scannet20() {
  std::vector<ClassInfo> classes;
  for (const BenchmarkClass& b : scannet20_classes()) {
    classes.push_back({b.nyu40_id, std::string(b.name), {b.color.r, b.color.g, b.color.b}});
  }
  return ClassSet("scannet20", std::move(classes));
}

ClassSet ClassSet::nyu40() {
  std::vector<ClassInfo> classes;
  for (uint16_t id = 1; id <= kNyu40ClassCount; ++id) {
    const Rgb8 c = nyu40_color(id);
    classes.push_back({id, std::string(nyu40_class_name(id)), {c.r, c.g, c.b}});
  }
  return ClassSet("nyu40", std::move(classes));
}

ClassSet ClassSet::from_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ScanError(path.string() + ": cannot open the class file");
  std::vector<ClassInfo> classes;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    long id = 0;
    int r = 0, g = 0, b = 0;
    std::string name, extra;
    if (!(fields >> id)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank
      throw ScanError(path.string() + ":" + std::to_string(number) + ": expected `id name r g b`");
    }
    if (!(fields >> name >> r >> g >> b) || (fields >> extra)) {
      throw ScanError(path.string() + ":" + std::to_string(number) + ": expected `id name r g b`");
    }
    if (id < 0 || id > 65535 || r < 0 || r > 255 || g < 0 || g > 255 || b < 0 || b > 255) {
      throw ScanError(path.string() + ":" + std::to_string(number) + ": id must be 0..65535 and colours 0..255");
    }
    classes.push_back({static_cast<uint16_t>(id), name,
                       {static_cast<uint8_t>(r), static_cast<uint8_t>(g), static_cast<uint8_t>(b)}});
  }
  try {
    return ClassSet(path.filename().string(), std::move(classes));
  } catch (const std::invalid_argument& e) {
    throw ScanError(path.string() + ": " + e.what());
  }
}

ClassSet ClassSet::parse(const std::string& spec) {
  if (spec == "scannet20") return scannet20();
  if (spec == "nyu40") return nyu40();
  return from_file(spec);
}

std::optional<size_t> ClassSet::index_of(uint16_t id) const {
  for (size_t i = 0; i < classes_.size(); ++i) {
    if (classes_[i].id == id) return i;
  }
  return std::nullopt;
}

}  // namespace semfuse::host
