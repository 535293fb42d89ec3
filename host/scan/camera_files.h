#pragma once
// The small text files scan folders keep their cameras in: whitespace-
// separated numbers for a 4x4 pose or extrinsic, and a pinhole intrinsic
// matrix as 3x3 (intrinsics.K.txt) or 4x4 (ScanNet's intrinsic_*.txt).
// Errors name the file and what is wrong. What the numbers must be to be
// fused (rigid, within ranges) is host/scan/camera_checks.h.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/camera/pinhole.h"

namespace semfuse::host {

// Every number in the file ("inf" and "nan" included); throws ScanError when
// the file cannot be opened or a token is not a number.
std::vector<double> read_numbers(const std::filesystem::path& file);

// A 4x4 matrix, row by row; throws ScanError unless the file holds 16 numbers.
Eigen::Matrix4d read_matrix4(const std::filesystem::path& file);

// A 3x3 or 4x4 intrinsic matrix, returned as its 3x3 part; throws ScanError
// unless it is a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1].
Eigen::Matrix3d read_intrinsic_matrix(const std::filesystem::path& file);

// Throws ScanError("<context>: ...") unless K is a pinhole matrix with
// positive focal lengths.
engine::PinholeIntrinsics pinhole_from(const Eigen::Matrix3d& K, const std::string& context);

}  // namespace semfuse::host
