#include "host/eval/labelled_points.h"

#include <cmath>
#include <sstream>
#include <string>

#include "host/scan/ply_reader.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {

namespace {

const PlyColumn* column(const PlyContents& c, const std::string& property) {
  const auto e = c.scalars.find("vertex");
  if (e == c.scalars.end()) return nullptr;
  const auto p = e->second.find(property);
  return p == e->second.end() ? nullptr : &p->second;
}

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

LabelledPoints read_labelled_points_ply(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ScanError(file + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw ScanError(file + ": is a folder, not a PLY file");
  const PlyContents c = read_ply_contents(path, {{"vertex", {"x", "y", "z", "label"}}});
  const PlyElement* vertex = c.header.find("vertex");
  if (!vertex) throw ScanError(file + ": no vertex element");
  const auto *x = column(c, "x"), *y = column(c, "y"), *z = column(c, "z");
  if (!x || !y || !z) throw ScanError(file + ": vertices need properties x, y and z");
  const auto* label = column(c, "label");
  if (!label) {
    throw ScanError(file + ": no vertex property 'label' (a labelled mesh carries one label id per vertex, "
                           "like ScanNet's *_vh_clean_2.labels.ply)");
  }
  LabelledPoints points;
  const size_t n = vertex->count;
  points.positions.resize(3 * n);
  points.labels.resize(n);
  for (size_t v = 0; v < n; ++v) {
    const double p[3] = {(*x)[v], (*y)[v], (*z)[v]};
    for (int a = 0; a < 3; ++a) {
      const float f = static_cast<float>(p[a]);
      if (!std::isfinite(f)) {
        throw ScanError(file + ": vertex " + std::to_string(v) + " has a non-finite position (" + number_text(p[0]) +
                        " " + number_text(p[1]) + " " + number_text(p[2]) + ")");
      }
      points.positions[3 * v + a] = f;
    }
    const double l = (*label)[v];
    if (!(l >= 0 && l <= 65535 && l == std::floor(l))) {
      throw ScanError(file + ": vertex " + std::to_string(v) + ": label " + number_text(l) +
                      " is not a label id 0..65535");
    }
    points.labels[v] = static_cast<uint16_t>(l);
  }
  return points;
}

}  // namespace semfuse::host
