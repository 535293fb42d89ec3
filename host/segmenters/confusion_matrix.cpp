#include "host/segmenters/confusion_matrix.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "host/scan/scan_source.h"

namespace semfuse::host {

namespace {

// nyu40 ids of the classes the built-in confusions name.
enum : uint16_t {
  kWall = 1, kFloor = 2, kCabinet = 3, kBed = 4, kChair = 5, kSofa = 6, kTable = 7, kDoor = 8, kWindow = 9,
  kBookshelf = 10, kPicture = 11, kCounter = 12, kDesk = 14, kCurtain = 16, kRefrigerator = 24,
  kShowerCurtain = 28, kToilet = 33, kSink = 34, kBathtub = 36, kOtherFurniture = 39,
};

// How often a region of the class is recognised as itself. Layout classes
// are large and easy; thin, rare or look-alike furniture is hard (the
// ordering follows per-class 2D IoUs reported for ScanNet networks).
struct Accuracy {
  uint16_t id;
  double accuracy;
};
constexpr Accuracy kAccuracy[] = {
    {kWall, 0.95},    {kFloor, 0.98},   {kCabinet, 0.81},      {kBed, 0.90},         {kChair, 0.88},
    {kSofa, 0.83},    {kTable, 0.83},   {kDoor, 0.86},         {kWindow, 0.83},      {kBookshelf, 0.83},
    {kPicture, 0.81}, {kCounter, 0.78}, {kDesk, 0.76},         {kCurtain, 0.83},     {kRefrigerator, 0.81},
    {kShowerCurtain, 0.76}, {kToilet, 0.90}, {kSink, 0.81},    {kBathtub, 0.86},     {kOtherFurniture, 0.74},
};
constexpr double kOtherAccuracy = 0.78;

// Look-alike pairs, both ways, with relative weights within a row's errors.
struct Confusion {
  uint16_t a, b;
  double weight;
};
constexpr Confusion kConfusions[] = {
    {kChair, kSofa, 3},          {kChair, kOtherFurniture, 1}, {kChair, kTable, 1},
    {kTable, kDesk, 3},          {kTable, kOtherFurniture, 1}, {kTable, kCounter, 1},
    {kCabinet, kCounter, 3},     {kCabinet, kOtherFurniture, 2}, {kCabinet, kBookshelf, 1},
    {kCabinet, kRefrigerator, 1}, {kCabinet, kDesk, 1},         {kCabinet, kDoor, 1},
    {kWall, kPicture, 2},        {kWall, kWindow, 2},           {kWall, kDoor, 2},
    {kWall, kCurtain, 1},        {kWall, kFloor, 0.5},          {kCurtain, kWindow, 3},
    {kCurtain, kShowerCurtain, 2}, {kShowerCurtain, kBathtub, 1}, {kDoor, kRefrigerator, 1},
    {kBed, kSofa, 2},            {kBed, kOtherFurniture, 1},    {kSofa, kOtherFurniture, 1},
    {kSink, kCounter, 2},        {kSink, kBathtub, 1},          {kSink, kToilet, 1},
    {kToilet, kBathtub, 1},      {kBookshelf, kOtherFurniture, 1}, {kDesk, kCounter, 1},
    {kDesk, kOtherFurniture, 1}, {kPicture, kWindow, 1},        {kBathtub, kFloor, 0.5},
};
// The share of a row's error that goes to its named look-alikes; the rest
// is spread evenly over every other class.
constexpr double kNamedShare = 0.75;

}  // namespace

ConfusionMatrix::ConfusionMatrix(size_t size, std::vector<double> weights)
    : size_(size), p_(std::move(weights)), mistake_(size * size, 0.0) {
  if (size_ == 0 || p_.size() != size_ * size_) throw std::invalid_argument("confusion matrix: wrong size");
  for (size_t t = 0; t < size_; ++t) {
    double sum = 0, off = 0;
    for (size_t c = 0; c < size_; ++c) {
      const double w = p_[t * size_ + c];
      if (!(w >= 0) || !std::isfinite(w)) throw std::invalid_argument("confusion matrix: negative or non-finite weight");
      sum += w;
      off += c == t ? 0 : w;
    }
    if (!(sum > 0)) throw std::invalid_argument("confusion matrix: row " + std::to_string(t) + " has no weight");
    for (size_t c = 0; c < size_; ++c) {
      p_[t * size_ + c] /= sum;
      if (c != t) {
        mistake_[t * size_ + c] = off > 0 ? p_[t * size_ + c] * sum / off : (size_ > 1 ? 1.0 / (size_ - 1) : 0.0);
      }
    }
  }
}

namespace {

uint32_t draw_from(const double* row, size_t n, double u, size_t fallback) {
  double acc = 0;
  size_t last = fallback;
  for (size_t c = 0; c < n; ++c) {
    if (row[c] <= 0) continue;
    acc += row[c];
    last = c;
    if (u < acc) return static_cast<uint32_t>(c);
  }
  return static_cast<uint32_t>(last);  // rounding left u just past the sum
}

}  // namespace

uint32_t ConfusionMatrix::draw(size_t truth, double u) const {
  return draw_from(&p_[truth * size_], size_, u, truth);
}

uint32_t ConfusionMatrix::draw_mistake(size_t truth, double u) const {
  if (size_ == 1) return 0;
  return draw_from(&mistake_[truth * size_], size_, u, truth == 0 ? 1 : 0);
}

ConfusionMatrix ConfusionMatrix::built_in(const ClassSet& classes) {
  const size_t n = classes.size();
  std::vector<double> w(n * n, 0.0);
  for (size_t t = 0; t < n; ++t) {
    double accuracy = kOtherAccuracy;
    for (const Accuracy& a : kAccuracy) {
      if (a.id == classes[t].id) accuracy = a.accuracy;
    }
    if (n == 1) accuracy = 1.0;
    // Named look-alikes of this class that are in the set.
    std::vector<double> named(n, 0.0);
    double named_sum = 0;
    for (const Confusion& c : kConfusions) {
      for (int way = 0; way < 2; ++way) {
        const uint16_t from = way ? c.b : c.a, to = way ? c.a : c.b;
        if (from != classes[t].id) continue;
        if (const auto j = classes.index_of(to)) {
          named[*j] += c.weight;
          named_sum += c.weight;
        }
      }
    }
    const double error = 1.0 - accuracy;
    const double even_share = named_sum > 0 ? 1.0 - kNamedShare : 1.0;
    for (size_t c = 0; c < n; ++c) {
      if (c == t) {
        w[t * n + c] = accuracy;
        continue;
      }
      w[t * n + c] = error * even_share / static_cast<double>(n - 1);
      if (named_sum > 0) w[t * n + c] += error * kNamedShare * named[c] / named_sum;
    }
  }
  return ConfusionMatrix(n, std::move(w));
}

ConfusionMatrix ConfusionMatrix::from_file(const std::filesystem::path& path, const ClassSet& classes) {
  std::ifstream in(path);
  if (!in) throw ScanError(path.string() + ": cannot open the confusion matrix");
  const size_t n = classes.size();
  std::vector<double> w(n * n, 0.0);
  std::vector<bool> has_row(n, false);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string where = path.string() + ":" + std::to_string(line_number) + ": ";
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream s(line);
    long long truth, predicted;
    double weight;
    if (!(s >> truth)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank line
      throw ScanError(where + "expected 'true_id predicted_id weight'");
    }
    std::string rest;
    if (!(s >> predicted >> weight) || (s >> rest)) throw ScanError(where + "expected 'true_id predicted_id weight'");
    const auto id_index = [&](long long id) {
      const auto i = id >= 0 && id < 65536 ? classes.index_of(static_cast<uint16_t>(id)) : std::nullopt;
      if (!i) throw ScanError(where + "class id " + std::to_string(id) + " is not in the class set " + classes.name());
      return *i;
    };
    const size_t t = id_index(truth), p = id_index(predicted);
    if (!(weight >= 0) || !std::isfinite(weight)) {
      throw ScanError(where + "weight " + std::to_string(weight) + " is negative or not finite");
    }
    w[t * n + p] += weight;
    has_row[t] = true;
  }
  for (size_t t = 0; t < n; ++t) {
    double sum = 0;
    for (size_t c = 0; c < n; ++c) sum += w[t * n + c];
    if (!has_row[t]) {
      w[t * n + t] = 1.0;  // not in the file: always recognised
    } else if (!(sum > 0)) {
      throw ScanError(path.string() + ": the row of class " + std::to_string(classes[t].id) + " (" + classes[t].name +
                      ") has no weight");
    }
  }
  return ConfusionMatrix(n, std::move(w));
}

}  // namespace semfuse::host
