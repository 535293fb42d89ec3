#include "host/eval/semantic_confusion.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "host/scan/class_names.h"

namespace semfuse::host {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

SemanticConfusion::SemanticConfusion(std::vector<uint16_t> class_ids)
    : ids_(std::move(class_ids)), column_of_id_(65536, -1) {
  if (ids_.empty()) throw std::invalid_argument("SemanticConfusion: no classes to score");
  if (ids_.size() > 32767) throw std::invalid_argument("SemanticConfusion: too many classes");
  for (size_t i = 0; i < ids_.size(); ++i) {
    if (ids_[i] == 0) throw std::invalid_argument("SemanticConfusion: label 0 means no label and cannot be scored");
    if (column_of_id_[ids_[i]] >= 0) {
      throw std::invalid_argument("SemanticConfusion: class " + std::to_string(ids_[i]) + " is listed twice");
    }
    column_of_id_[ids_[i]] = static_cast<int16_t>(i);
  }
  counts_.assign(ids_.size() * column_count(), 0);
}

SemanticConfusion SemanticConfusion::scannet20() {
  std::vector<uint16_t> ids;
  for (const BenchmarkClass& c : scannet20_classes()) ids.push_back(c.nyu40_id);
  return SemanticConfusion(std::move(ids));
}

std::optional<size_t> SemanticConfusion::index_of(uint16_t id) const {
  const int16_t c = column_of_id_[id];
  if (c < 0) return std::nullopt;
  return static_cast<size_t>(c);
}

void SemanticConfusion::add(uint16_t gt, uint16_t pred, uint64_t count) {
  const int16_t row = column_of_id_[gt];
  if (row < 0) {
    ignored_ += count;
    return;
  }
  const int16_t column = column_of_id_[pred];
  counts_[static_cast<size_t>(row) * column_count() + (column < 0 ? unknown_column() : static_cast<size_t>(column))] +=
      count;
  scored_ += count;
}

uint64_t SemanticConfusion::row_sum(size_t row) const {
  uint64_t sum = 0;
  for (size_t c = 0; c < column_count(); ++c) sum += at(row, c);
  return sum;
}

uint64_t SemanticConfusion::correct() const {
  uint64_t sum = 0;
  for (size_t c = 0; c < class_count(); ++c) sum += at(c, c);
  return sum;
}

ClassScore SemanticConfusion::score(size_t row) const {
  ClassScore s;
  s.id = ids_.at(row);
  s.tp = at(row, row);
  s.gt_count = row_sum(row);
  s.fn = s.gt_count - s.tp;
  for (size_t r = 0; r < class_count(); ++r) {
    if (r != row) s.fp += at(r, row);
  }
  s.pred_count = s.tp + s.fp;
  const uint64_t denominator = s.tp + s.fp + s.fn;
  s.iou = denominator == 0 ? kNaN : static_cast<double>(s.tp) / static_cast<double>(denominator);
  s.accuracy = s.gt_count == 0 ? kNaN : static_cast<double>(s.tp) / static_cast<double>(s.gt_count);
  return s;
}

std::vector<ClassScore> SemanticConfusion::scores() const {
  std::vector<ClassScore> out;
  for (size_t c = 0; c < class_count(); ++c) out.push_back(score(c));
  return out;
}

double SemanticConfusion::mean_iou() const {
  double sum = 0.0;
  size_t n = 0;
  for (const ClassScore& s : scores()) {
    if (std::isnan(s.iou)) continue;
    sum += s.iou;
    ++n;
  }
  return n == 0 ? kNaN : sum / static_cast<double>(n);
}

size_t SemanticConfusion::iou_class_count() const {
  size_t n = 0;
  for (const ClassScore& s : scores()) n += !std::isnan(s.iou);
  return n;
}

double SemanticConfusion::global_accuracy() const {
  return scored_ == 0 ? kNaN : static_cast<double>(correct()) / static_cast<double>(scored_);
}

double SemanticConfusion::mean_class_accuracy() const {
  double sum = 0.0;
  size_t n = 0;
  for (const ClassScore& s : scores()) {
    if (s.gt_count == 0) continue;
    sum += s.accuracy;
    ++n;
  }
  return n == 0 ? kNaN : sum / static_cast<double>(n);
}

double SemanticConfusion::weighted_class_accuracy() const {
  if (scored_ == 0) return kNaN;
  double sum = 0.0;
  for (const ClassScore& s : scores()) {
    if (s.gt_count == 0) continue;
    sum += static_cast<double>(s.gt_count) / static_cast<double>(scored_) * s.accuracy;
  }
  return sum;
}

}  // namespace semfuse::host
