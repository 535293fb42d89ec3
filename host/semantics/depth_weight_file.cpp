#include "host/semantics/depth_weight_file.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "host/scan/scan_source.h"

namespace semfuse::host {

DepthWeightFile read_depth_weight_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScanError(name + ": cannot open the W^D file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    throw ScanError(name + ": not JSON (a W^D file is what `semfuse fit-depth-weight --json` writes)");
  }
  auto field = [&](const char* key) -> const nlohmann::json& {
    if (!j.is_object() || !j.contains(key)) {
      throw ScanError(name + ": no \"" + std::string(key) +
                      "\" (a W^D file is what `semfuse fit-depth-weight --json` writes)");
    }
    return j.at(key);
  };
  auto finite_numbers = [&](const char* key, size_t count) {
    const nlohmann::json& a = field(key);
    std::vector<double> out;
    if (a.is_array() && a.size() == count) {
      for (const nlohmann::json& v : a) {
        if (!v.is_number() || !std::isfinite(v.get<double>())) break;
        out.push_back(v.get<double>());
      }
    }
    if (out.size() != count) {
      throw ScanError(name + ": \"" + std::string(key) + "\" must be " + std::to_string(count) + " finite numbers");
    }
    return out;
  };
  DepthWeightFile file;
  const std::vector<double> c = finite_numbers("coefficients", 5);
  std::copy(c.begin(), c.end(), file.curve.coefficients.begin());
  const std::vector<double> range = finite_numbers("depth_range", 2);
  if (!(range[0] >= 0.0 && range[0] < range[1] && range[1] <= 100.0)) {
    throw ScanError(name + ": \"depth_range\" must be two depths 0 <= lo < hi <= 100 metres");
  }
  file.curve.depth_lo = range[0];
  file.curve.depth_hi = range[1];
  const nlohmann::json& semantics = field("semantics");
  if (!semantics.is_string()) throw ScanError(name + ": \"semantics\" must be a string");
  file.semantics = semantics.get<std::string>();
  if (j.contains("source") && j.at("source").is_string()) file.source = j.at("source").get<std::string>();
  return file;
}

}  // namespace semfuse::host
