#include "host/scan/camera_files.h"

#include <cmath>
#include <fstream>

#include "host/scan/message_text.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace fs = std::filesystem;

std::vector<double> read_numbers(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw ScanError(file.string() + ": cannot open");
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    try {
      size_t used = 0;
      values.push_back(std::stod(token, &used));
      if (used != token.size()) throw std::invalid_argument(token);
    } catch (const std::exception&) {
      // "inf"/"nan" parse through stod; anything else is not a number.
      throw ScanError(file.string() + ": '" + printable(token) + "' is not a number");
    }
  }
  return values;
}

Eigen::Matrix4d read_matrix4(const fs::path& file) {
  const std::vector<double> v = read_numbers(file);
  if (v.size() != 16) {
    throw ScanError(file.string() + ": expected 16 numbers (a 4x4 matrix), found " + std::to_string(v.size()));
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[r * 4 + c];
  }
  return m;
}

Eigen::Matrix3d read_intrinsic_matrix(const fs::path& file) {
  const std::vector<double> v = read_numbers(file);
  if (v.size() != 9 && v.size() != 16) {
    throw ScanError(file.string() + ": expected a 3x3 or 4x4 intrinsic matrix, found " + std::to_string(v.size()) +
                    " numbers");
  }
  const int n = v.size() == 9 ? 3 : 4;
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K(r, c) = v[r * n + c];
  }
  pinhole_from(K, file.string());
  return K;
}

engine::PinholeIntrinsics pinhole_from(const Eigen::Matrix3d& K, const std::string& context) {
  if (!K.allFinite() || !(K(0, 0) > 0 && K(1, 1) > 0) || K(0, 1) != 0 || K(1, 0) != 0 || K(2, 0) != 0 ||
      K(2, 1) != 0 || K(2, 2) != 1) {
    throw ScanError(context + ": not a pinhole intrinsic matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  }
  return {static_cast<float>(K(0, 0)), static_cast<float>(K(1, 1)), static_cast<float>(K(0, 2)),
          static_cast<float>(K(1, 2))};
}

}  // namespace semfuse::host
