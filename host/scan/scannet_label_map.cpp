#include "host/scan/scannet_label_map.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "host/runtime/atomic_file.h"
#include "host/scan/class_names.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

// The columns of ScanNet's own file, in its order.
const std::vector<std::string>& scannet_columns() {
  static const std::vector<std::string> columns = {
      "id",           "raw_category", "category",   "count",          "nyu40id",      "eigen13id",
      "nyuClass",     "nyu40class",   "eigen13class", "ModelNet40",   "ModelNet10",   "ShapeNetCore55",
      "synsetoffset", "wnsynsetid",   "wnsynsetkey", "mpcat40",        "mpcat40index",
  };
  return columns;
}

bool is_typed_column(const std::string& name) {
  return name == "id" || name == "raw_category" || name == "category" || name == "count" || name == "nyu40id" ||
         name == "nyu40class";
}

// One line of a tab-separated file, with the quoting Python's csv module
// uses: a field that starts with '"' runs to the closing quote, "" inside it
// is one quote. Returns false on an unterminated quote.
bool split_fields(const std::string& line, std::vector<std::string>& fields) {
  fields.assign(1, "");
  size_t i = 0;
  bool field_start = true;
  while (i < line.size()) {
    const char c = line[i];
    if (field_start && c == '"') {
      ++i;
      while (true) {
        if (i >= line.size()) return false;
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            fields.back() += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        fields.back() += line[i++];
      }
      field_start = false;
      continue;
    }
    if (c == '\t') {
      fields.emplace_back();
      field_start = true;
    } else {
      fields.back() += c;
      field_start = false;
    }
    ++i;
  }
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ')) s.remove_suffix(1);
  return s;
}

std::optional<uint64_t> parse_unsigned(std::string_view text) {
  text = trim(text);
  uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

std::string quote_field(const std::string& field) {
  if (field.find_first_of("\t\n\r") != std::string::npos) {
    throw std::invalid_argument("label map field '" + field + "' holds a tab or a line break");
  }
  if (field.empty() || field.front() != '"') return field;
  std::string out = "\"";
  for (char c : field) {
    out += c;
    if (c == '"') out += '"';
  }
  return out + "\"";
}

}  // namespace

ScanNetLabelMap::ScanNetLabelMap(std::vector<LabelMapEntry> entries) {
  for (LabelMapEntry& e : entries) {
    const std::string problem = add(std::move(e));
    if (!problem.empty()) throw std::invalid_argument("label map: " + problem);
  }
}

std::string ScanNetLabelMap::add(LabelMapEntry entry) {
  if (entry.nyu40id > kNyu40ClassCount) {
    return "nyu40id " + std::to_string(entry.nyu40id) + " of '" + entry.raw_category + "' is above 40";
  }
  if (by_label_id_.count(entry.id)) return "id " + std::to_string(entry.id) + " appears twice";
  const auto raw = by_raw_category_.find(entry.raw_category);
  if (raw != by_raw_category_.end() && raw->second != entry.nyu40id) {
    return "raw category '" + entry.raw_category + "' maps to nyu40id " + std::to_string(raw->second) + " and " +
           std::to_string(entry.nyu40id);
  }
  by_label_id_[entry.id] = entry.nyu40id;
  by_raw_category_[entry.raw_category] = entry.nyu40id;
  entries_.push_back(std::move(entry));
  return {};
}

std::optional<uint16_t> ScanNetLabelMap::nyu40_of_raw_category(std::string_view raw_category) const {
  const auto it = by_raw_category_.find(std::string(raw_category));
  if (it == by_raw_category_.end()) return std::nullopt;
  return it->second;
}

std::optional<uint16_t> ScanNetLabelMap::nyu40_of_label_id(uint32_t label_id) const {
  const auto it = by_label_id_.find(label_id);
  if (it == by_label_id_.end()) return std::nullopt;
  return it->second;
}

ScanNetLabelMap read_scannet_label_map(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScanError(path.string() + ": cannot open");
  const std::string file = path.string();
  std::string line;
  size_t line_number = 0;
  auto next_line = [&]() {
    if (!std::getline(in, line)) return false;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };

  std::vector<std::string> header;
  if (!next_line() || !split_fields(line, header) || header.size() < 2) {
    throw ScanError(file + ": not a label map (no tab-separated header line)");
  }
  std::unordered_map<std::string, size_t> column;
  for (size_t i = 0; i < header.size(); ++i) {
    if (column.count(header[i])) throw ScanError(file + ": header names column '" + header[i] + "' twice");
    column[header[i]] = i;
  }
  for (const char* required : {"id", "raw_category", "nyu40id"}) {
    if (!column.count(required)) throw ScanError(file + ": missing column '" + std::string(required) + "' in the header");
  }

  ScanNetLabelMap map;
  std::vector<std::string> fields;
  while (next_line()) {
    if (line.empty()) continue;
    const std::string at = file + ": line " + std::to_string(line_number) + ": ";
    if (!split_fields(line, fields)) throw ScanError(at + "unterminated quote");
    if (fields.size() > header.size()) {
      throw ScanError(at + std::to_string(fields.size()) + " fields, but the header has " +
                      std::to_string(header.size()) + " columns");
    }
    fields.resize(header.size());  // short rows: the missing fields are empty
    auto field = [&](const char* name) -> const std::string& { return fields[column.at(name)]; };
    auto number = [&](const char* name, uint64_t max) -> uint64_t {
      const auto v = parse_unsigned(field(name));
      if (!v || *v > max) {
        throw ScanError(at + "column '" + name + "' holds '" + field(name) + "', expected a whole number 0.." +
                        std::to_string(max));
      }
      return *v;
    };

    LabelMapEntry e;
    e.id = static_cast<uint32_t>(number("id", UINT32_MAX));
    e.raw_category = field("raw_category");
    e.nyu40id = static_cast<uint16_t>(number("nyu40id", kNyu40ClassCount));
    if (column.count("category")) e.category = field("category");
    if (column.count("count") && !trim(field("count")).empty()) e.count = static_cast<uint32_t>(number("count", UINT32_MAX));
    if (column.count("nyu40class")) e.nyu40class = field("nyu40class");
    for (size_t i = 0; i < header.size(); ++i) {
      if (!is_typed_column(header[i])) e.other_columns.emplace_back(header[i], fields[i]);
    }
    const std::string problem = map.add(std::move(e));
    if (!problem.empty()) throw ScanError(at + problem);
  }
  if (in.bad()) throw ScanError(file + ": read failed");
  return map;
}

void write_scannet_label_map(const std::filesystem::path& path, const ScanNetLabelMap& map) {
  std::vector<std::string> columns = scannet_columns();
  for (const LabelMapEntry& e : map.entries()) {
    for (const auto& [name, value] : e.other_columns) {
      if (std::find(columns.begin(), columns.end(), name) == columns.end()) columns.push_back(name);
    }
  }
  std::ostringstream out;
  for (size_t i = 0; i < columns.size(); ++i) out << (i ? "\t" : "") << quote_field(columns[i]);
  out << '\n';
  for (const LabelMapEntry& e : map.entries()) {
    for (size_t i = 0; i < columns.size(); ++i) {
      const std::string& c = columns[i];
      std::string value;
      if (c == "id") {
        value = std::to_string(e.id);
      } else if (c == "raw_category") {
        value = e.raw_category;
      } else if (c == "category") {
        value = e.category;
      } else if (c == "count") {
        value = std::to_string(e.count);
      } else if (c == "nyu40id") {
        value = std::to_string(e.nyu40id);
      } else if (c == "nyu40class") {
        value = !e.nyu40class.empty() || e.nyu40id == 0 ? e.nyu40class : std::string(nyu40_class_name(e.nyu40id));
      } else {
        for (const auto& [name, v] : e.other_columns) {
          if (name == c) value = v;
        }
      }
      out << (i ? "\t" : "") << quote_field(value);
    }
    out << '\n';
  }
  write_file_atomically(path, out.str());
}

std::vector<uint16_t> label_image_to_nyu40(const ScanNetLabelMap& map, std::span<const uint16_t> label_ids,
                                           const std::string& source) {
  // A table over every uint16 id keeps the per-pixel work to one load.
  constexpr int32_t kAbsent = -1;
  std::vector<int32_t> table(65536, kAbsent);
  for (const LabelMapEntry& e : map.entries()) {
    if (e.id < table.size()) table[e.id] = e.nyu40id;
  }
  table[0] = 0;  // no label, whatever the map says
  std::vector<uint16_t> out(label_ids.size());
  for (size_t i = 0; i < label_ids.size(); ++i) {
    const int32_t v = table[label_ids[i]];
    if (v == kAbsent) {
      throw ScanError(source + ": label id " + std::to_string(label_ids[i]) + " (pixel " + std::to_string(i) +
                      ") is not in the label map");
    }
    out[i] = static_cast<uint16_t>(v);
  }
  return out;
}

}  // namespace semfuse::host
