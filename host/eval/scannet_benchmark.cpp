#include "host/eval/scannet_benchmark.h"

#include <charconv>
#include <fstream>
#include <stdexcept>

#include "host/runtime/atomic_file.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {

void write_benchmark_labels(const std::filesystem::path& path, std::span<const uint16_t> labels) {
  std::string text;
  text.reserve(labels.size() * 3);
  char digits[8];
  for (uint16_t l : labels) {
    const auto end = std::to_chars(digits, digits + sizeof(digits), l).ptr;
    text.append(digits, end);
    text.push_back('\n');
  }
  write_file_atomically(path, text);
}

std::vector<uint16_t> read_benchmark_labels(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw ScanError(path.string() + ": cannot open");
  std::vector<uint16_t> labels;
  std::string line;
  size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;  // loadtxt skips blank lines
    size_t last = line.find_last_not_of(" \t\r");
    unsigned value = 0;
    const char* begin = line.data() + first;
    const char* end = line.data() + last + 1;
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (ec != std::errc() || ptr != end || value > 65535) {
      throw ScanError(path.string() + ": line " + std::to_string(number) + ": '" + line.substr(first, last + 1 - first) +
                      "' is not a label id 0..65535");
    }
    labels.push_back(static_cast<uint16_t>(value));
  }
  return labels;
}

void accumulate_vertex_labels(SemanticConfusion& confusion, std::span<const uint16_t> ground_truth,
                              std::span<const uint16_t> predicted) {
  if (ground_truth.size() != predicted.size()) {
    throw std::invalid_argument(std::to_string(predicted.size()) + " predicted labels for " +
                                std::to_string(ground_truth.size()) + " ground-truth vertices");
  }
  for (size_t v = 0; v < ground_truth.size(); ++v) confusion.add(ground_truth[v], predicted[v]);
}

}  // namespace semfuse::host
