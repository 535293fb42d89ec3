#include "host/semantics/reliability.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace semfuse::host {

double DepthAccuracyCurve::at(double depth_m) const {
  const double d = std::clamp(depth_m, depth_lo, depth_hi);
  double value = 0.0;
  for (int k = 4; k >= 0; --k) value = value * d + coefficients[k];
  return std::clamp(value, 0.0, 1.0);
}

DepthAccuracyCurve DepthAccuracyCurve::fit(const std::vector<double>& depths, const std::vector<double>& accuracies,
                                           const std::vector<double>& weights) {
  if (depths.size() != accuracies.size() || depths.size() != weights.size()) {
    throw std::invalid_argument("depth-weight fit: samples of different lengths");
  }
  size_t used = 0;
  for (double w : weights) used += w > 0.0;
  if (used < 5) throw std::invalid_argument("depth-weight fit: needs at least 5 depth bins with pixels");
  Eigen::MatrixXd a(depths.size(), 5);
  Eigen::VectorXd b(depths.size());
  DepthAccuracyCurve curve;
  curve.depth_lo = std::numeric_limits<double>::max();
  curve.depth_hi = 0.0;
  for (size_t i = 0; i < depths.size(); ++i) {
    const double s = std::sqrt(std::max(weights[i], 0.0));
    double power = 1.0;
    for (int k = 0; k < 5; ++k, power *= depths[i]) a(i, k) = s * power;
    b(i) = s * accuracies[i];
    if (weights[i] > 0.0) {
      curve.depth_lo = std::min(curve.depth_lo, depths[i]);
      curve.depth_hi = std::max(curve.depth_hi, depths[i]);
    }
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  for (int k = 0; k < 5; ++k) curve.coefficients[k] = c(k);
  return curve;
}

DepthAccuracyCurve DepthAccuracyCurve::paper_like() {
  // Accuracy of a 2D network by depth, as the paper's Fig. 4 shows it for
  // RDFNet on ScanNet: poor up close, best around 2 m, slowly worse beyond.
  const std::vector<double> d = {0.3, 0.5, 0.8, 1.2, 1.6, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5};
  const std::vector<double> acc = {0.35, 0.55, 0.72, 0.82, 0.87, 0.88, 0.86, 0.82, 0.77, 0.72, 0.68};
  return fit(d, acc, std::vector<double>(d.size(), 1.0));
}

DepthAccuracyCurve DepthAccuracyCurve::parse(const std::string& text) {
  DepthAccuracyCurve curve;
  auto number = [](const std::string& field) {
    size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != field.size() || !std::isfinite(value)) {
      throw std::invalid_argument("depth weight: '" + field + "' is not a number");
    }
    return value;
  };
  const size_t at = text.find('@');
  std::istringstream in(text.substr(0, at));
  std::string field;
  int k = 0;
  while (std::getline(in, field, ',')) {
    if (k >= 5) throw std::invalid_argument("depth weight: expected 5 coefficients c0,c1,c2,c3,c4");
    curve.coefficients[k++] = number(field);
  }
  if (k != 5) throw std::invalid_argument("depth weight: expected 5 coefficients c0,c1,c2,c3,c4");
  if (at != std::string::npos) {
    const std::string range = text.substr(at + 1);
    const size_t colon = range.find(':');
    if (colon == std::string::npos) throw std::invalid_argument("depth weight: expected @LO:HI after the coefficients");
    curve.depth_lo = number(range.substr(0, colon));
    curve.depth_hi = number(range.substr(colon + 1));
    if (!(curve.depth_lo >= 0.0 && curve.depth_lo < curve.depth_hi && curve.depth_hi <= 100.0)) {
      throw std::invalid_argument("depth weight: the range @LO:HI must have 0 <= LO < HI <= 100 metres");
    }
  }
  return curve;
}

std::string DepthAccuracyCurve::to_string() const {
  std::ostringstream out;
  out.precision(9);
  for (int k = 0; k < 5; ++k) out << (k ? "," : "") << coefficients[k];
  const DepthAccuracyCurve unbounded;
  if (depth_lo != unbounded.depth_lo || depth_hi != unbounded.depth_hi) out << "@" << depth_lo << ":" << depth_hi;
  return out.str();
}

ReliabilityWeights compute_reliability(const uint16_t* depth, uint32_t width, uint32_t height, float depth_unit,
                                       const DepthAccuracyCurve& curve, const BoundaryWeightParams& boundary,
                                       bool naive) {
  const size_t pixels = static_cast<size_t>(width) * height;
  ReliabilityWeights w;
  w.depth_weight.assign(pixels, 1.0f);
  w.boundary_weight.assign(pixels, 1.0f);
  if (naive) return w;

  // Depth range in the window from a min and a max filter; missing depth
  // takes part in neither.
  cv::Mat for_min(static_cast<int>(height), static_cast<int>(width), CV_32F);
  cv::Mat for_max(static_cast<int>(height), static_cast<int>(width), CV_32F);
  for (size_t p = 0; p < pixels; ++p) {
    const float d = static_cast<float>(depth[p]) * depth_unit;
    for_min.ptr<float>()[p] = depth[p] ? d : std::numeric_limits<float>::max();
    for_max.ptr<float>()[p] = depth[p] ? d : 0.0f;
    w.depth_weight[p] = depth[p] ? static_cast<float>(curve.at(d)) : 0.0f;
  }
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(boundary.window, boundary.window));
  cv::Mat d_min, d_max;
  cv::erode(for_min, d_min, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::dilate(for_max, d_max, kernel, cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  for (size_t p = 0; p < pixels; ++p) {
    if (!depth[p]) continue;
    const double lo = d_min.ptr<float>()[p], hi = d_max.ptr<float>()[p];
    if (hi - lo <= boundary.jump) continue;
    const double r = (static_cast<double>(depth[p]) * depth_unit - lo) / (hi - lo);
    w.boundary_weight[p] = static_cast<float>(1.0 / (1.0 + std::exp(-boundary.alpha * (r - boundary.beta))));
  }
  return w;
}

}  // namespace semfuse::host
