#include "host/segmenters/onnx_segmenter.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "engine/util/stopwatch.h"
#include "host/segmenters/class_scores.h"
#include "host/segmenters/confidence_resize.h"

namespace semfuse::host {

namespace fs = std::filesystem;

namespace {

bool planar(TensorLayout layout) { return layout == TensorLayout::nchw || layout == TensorLayout::chw; }
bool batched(TensorLayout layout) { return layout == TensorLayout::nchw || layout == TensorLayout::nhwc; }

std::vector<int64_t> input_dims(TensorLayout layout, int64_t channels, int64_t height, int64_t width) {
  switch (layout) {
    case TensorLayout::nchw: return {1, channels, height, width};
    case TensorLayout::chw: return {channels, height, width};
    case TensorLayout::nhwc: return {1, height, width, channels};
    case TensorLayout::hwc: return {height, width, channels};
  }
  return {};
}

// Spatial size and class axis of a score tensor under `layout`; nothing
// when its rank does not fit the layout.
struct ScoreShape {
  int64_t classes = 0, height = 0, width = 0;
};
std::optional<ScoreShape> score_shape(const TensorView& t, TensorLayout layout) {
  const size_t rank = batched(layout) ? 4 : 3;
  if (t.dims.size() != rank || (batched(layout) && t.dims[0] != 1)) return std::nullopt;
  const int64_t* d = t.dims.data() + (batched(layout) ? 1 : 0);
  if (planar(layout)) return ScoreShape{d[0], d[1], d[2]};
  return ScoreShape{d[2], d[0], d[1]};
}

}  // namespace

OnnxSegmenter::OnnxSegmenter(const fs::path& model, const ClassSet& classes, OnnxSegmenterOptions options)
    : model_(model), class_count_(classes.size()) {
  std::error_code ec;
  if (!fs::is_regular_file(model_, ec)) throw ScanError(model_.string() + ": no such model file");
  contract_ = ModelContract::read(options.contract.empty() ? find_model_contract(model_) : options.contract);
  for (size_t i = 0; i < classes.size(); ++i) run_ids_.push_back(classes[i].id);
  bool any = false;
  for (const ModelClass& c : contract_.classes) {
    const std::optional<size_t> at = c.id == 0 ? std::nullopt : classes.index_of(c.id);
    run_index_.push_back(at ? static_cast<int32_t>(*at) : -1);
    any = any || at.has_value();
  }
  if (!any) {
    throw ScanError(contract_.file.string() + ": none of the model's " + std::to_string(contract_.classes.size()) +
                    " classes is in the run's class set (" + classes.name() + ")");
  }
  try {
    sidecar_ = std::make_unique<SidecarClient>(options.sidecar);
    const SidecarModelInfo info = sidecar_->load(model_);
    auto require = [&](const std::vector<std::string>& names, const std::string& name, const char* what) {
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        std::string list;
        for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
        throw ScanError(contract_.file.string() + ": the contract names " + what + " '" + name +
                        "', and the model has " + (list.empty() ? "none" : list));
      }
    };
    for (const ModelInput& in : contract_.inputs) require(info.inputs, in.name, "input");
    if (contract_.task == ModelTask::semantic) {
      require(info.outputs, contract_.scores_output, "output");
    } else {
      for (const std::string* name : {&contract_.boxes_output, &contract_.classes_output,
                                      &contract_.scores_output_instances, &contract_.masks_output}) {
        require(info.outputs, *name, "output");
      }
    }
  } catch (const SidecarError& e) {
    throw ScanError(model_.string() + ": " + e.what());
  }
  input_buffers_.resize(contract_.inputs.size());
}

OnnxSegmenter::~OnnxSegmenter() {
  if (sidecar_) sidecar_->shutdown();
}

std::string OnnxSegmenter::describe() const {
  return std::string("onnx model ") + model_.string() +
         (contract_.task == ModelTask::semantic ? " (semantic)" : " (instance)");
}

void OnnxSegmenter::bad_output(const std::string& what) const {
  throw ScanError(model_.string() + ": " + what + " (contract " + contract_.file.filename().string() + ")");
}

SegmentDetails OnnxSegmenter::take_details() {
  SegmentDetails out = std::move(details_);
  details_ = SegmentDetails{};
  return out;
}

void OnnxSegmenter::fill_inputs(const Frame& frame) {
  const uint32_t mw = contract_.size ? contract_.size->first : frame.width;
  const uint32_t mh = contract_.size ? contract_.size->second : frame.height;
  const bool shrink = mw <= frame.width && mh <= frame.height;
  cv::Mat color, depth;
  for (size_t i = 0; i < contract_.inputs.size(); ++i) {
    const ModelInput& in = contract_.inputs[i];
    if (in.kind != InputKind::depth && color.empty()) {
      if (frame.rgba.empty()) {
        throw ScanError("the frame has no colour image, and the model's input '" + in.name + "' needs one");
      }
      const cv::Mat src(static_cast<int>(frame.height), static_cast<int>(frame.width), CV_8UC4,
                        const_cast<uint32_t*>(frame.rgba.data()));
      if (mw == frame.width && mh == frame.height) {
        color = src;
      } else {
        // Area averaging when shrinking (no aliasing), bilinear when growing.
        cv::resize(src, color, cv::Size(static_cast<int>(mw), static_cast<int>(mh)), 0, 0,
                   shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
      }
    }
    if (in.kind != InputKind::rgb && depth.empty()) {
      const cv::Mat src(static_cast<int>(frame.height), static_cast<int>(frame.width), CV_16UC1,
                        const_cast<uint16_t*>(frame.depth.data()));
      // Nearest: blending depth across an edge invents surfaces, and blending
      // with 0 (no depth) invents near ones.
      if (mw == frame.width && mh == frame.height) {
        depth = src;
      } else {
        cv::resize(src, depth, cv::Size(static_cast<int>(mw), static_cast<int>(mh)), 0, 0, cv::INTER_NEAREST);
      }
    }
    const uint32_t n = in.channels();
    const size_t pixels = static_cast<size_t>(mw) * mh;
    std::vector<float>& buffer = input_buffers_[i];
    buffer.resize(pixels * n);
    // value = x * a[c] + b[c], the contract's (x / scale - mean) / std.
    float a[4], b[4];
    int byte_of[4] = {0, 1, 2, -1};  // RGBA bytes: R lowest
    for (uint32_t c = 0; c < n; ++c) {
      const bool is_depth = in.kind == InputKind::depth || c == 3;
      const float scale = is_depth ? 1.0f : in.color_scale;
      a[c] = (is_depth ? frame.depth_unit : 1.0f) / (scale * in.std[c]);
      b[c] = -in.mean[c] / in.std[c];
      if (is_depth) byte_of[c] = -1;
    }
    if (in.bgr) std::swap(byte_of[0], byte_of[2]);
    if (in.kind == InputKind::depth) byte_of[0] = -1;
    const uint8_t* rgba = color.empty() ? nullptr : color.ptr<uint8_t>();
    const uint16_t* d = depth.empty() ? nullptr : depth.ptr<uint16_t>();
    // Element (c, p) lives at c * c_stride + p * p_stride.
    const bool is_planar = planar(in.layout);
    const size_t c_stride = is_planar ? pixels : 1, p_stride = is_planar ? 1 : n;
    for (uint32_t c = 0; c < n; ++c) {
      float* dst = buffer.data() + c * c_stride;
      if (byte_of[c] >= 0) {
        const uint8_t* src = rgba + byte_of[c];
        for (size_t p = 0; p < pixels; ++p) dst[p * p_stride] = static_cast<float>(src[p * 4]) * a[c] + b[c];
      } else {
        for (size_t p = 0; p < pixels; ++p) dst[p * p_stride] = static_cast<float>(d[p]) * a[c] + b[c];
      }
    }
  }
}

ClassConfidences OnnxSegmenter::semantic_output(const SidecarInferResult& result, uint32_t width, uint32_t height) {
  const TensorView* t = result.find(contract_.scores_output);
  if (!t) bad_output("the model gave no output named '" + contract_.scores_output + "'");
  if (t->type != TensorType::float32) {
    bad_output("output '" + t->name + "' holds " + tensor_type_name(t->type) + ", expected float32");
  }
  const size_t m = contract_.classes.size();
  const std::optional<ScoreShape> shape = score_shape(*t, contract_.scores_layout);
  const std::string expected = std::string(tensor_layout_name(contract_.scores_layout)) + " with " +
                               std::to_string(m) + " classes";
  if (!shape || shape->classes != static_cast<int64_t>(m) || shape->height < 1 || shape->width < 1) {
    bad_output("output '" + t->name + "' has shape " + t->shape_text() + ", expected " + expected);
  }
  const size_t h = static_cast<size_t>(shape->height), w = static_cast<size_t>(shape->width);
  const size_t pixels = h * w, k = class_count_;
  const bool is_planar = planar(contract_.scores_layout);
  const float* in = t->as<float>();
  std::vector<float> low(pixels * k);
  bool any_empty = false;
  try {
    any_empty = class_scores_to_confidences(in, pixels, m, is_planar, contract_.scores_are_logits, run_index_, k,
                                            low.data());
  } catch (const std::domain_error&) {
    bad_output("output '" + t->name + "' holds non-finite values");
  }
  ClassConfidences conf;
  conf.width = width;
  conf.height = height;
  conf.classes = static_cast<uint32_t>(k);
  if (w == width && h == height) {
    conf.values = std::move(low);
    return conf;
  }
  conf.values.resize(static_cast<size_t>(width) * height * k);
  // Bilinear blends of unit-sum vectors still sum to 1; only next to pixels
  // without information does a renormalisation pass have work.
  resize_confidences_bilinear(low.data(), w, h, conf.values.data(), width, height, k);
  if (any_empty) {
    for (size_t p = 0; p < conf.pixel_count(); ++p) {
      float* v = conf.values.data() + p * k;
      float sum = 0.0f;
      for (size_t c = 0; c < k; ++c) sum += v[c];
      if (sum > 1e-3f) {
        for (size_t c = 0; c < k; ++c) v[c] /= sum;
      } else {
        std::fill(v, v + k, 0.0f);
      }
    }
  }
  return conf;
}

ClassConfidences OnnxSegmenter::instance_output(const SidecarInferResult& result, uint32_t width, uint32_t height,
                                                uint32_t model_width, uint32_t model_height) {
  auto output = [&](const std::string& name) {
    const TensorView* t = result.find(name);
    if (!t) bad_output("the model gave no output named '" + name + "'");
    return t;
  };
  const TensorView* boxes = output(contract_.boxes_output);
  const TensorView* labels = output(contract_.classes_output);
  const TensorView* scores = output(contract_.scores_output_instances);
  const TensorView* masks = output(contract_.masks_output);
  if (boxes->type != TensorType::float32 || boxes->dims.size() != 2 || boxes->dims[1] != 4) {
    bad_output("output '" + boxes->name + "' has shape " + boxes->shape_text() + " " +
               tensor_type_name(boxes->type) + ", expected [N,4] float32");
  }
  const int64_t n = boxes->dims[0];
  if ((labels->type != TensorType::int64 && labels->type != TensorType::int32) || labels->dims.size() != 1 ||
      labels->dims[0] != n) {
    bad_output("output '" + labels->name + "' has shape " + labels->shape_text() + " " +
               tensor_type_name(labels->type) + ", expected [" + std::to_string(n) + "] int64");
  }
  if (scores->type != TensorType::float32 || scores->dims.size() != 1 || scores->dims[0] != n) {
    bad_output("output '" + scores->name + "' has shape " + scores->shape_text() + ", expected [" +
               std::to_string(n) + "] float32");
  }
  const bool mask_ok = masks->type == TensorType::float32 && masks->dims.size() >= 3 && masks->dims.size() <= 4 &&
                       masks->dims[0] == n && (masks->dims.size() == 3 || masks->dims[1] == 1) &&
                       masks->dims.back() > 0 && masks->dims[masks->dims.size() - 2] > 0;
  if (!mask_ok) {
    bad_output("output '" + masks->name + "' has shape " + masks->shape_text() + ", expected [" + std::to_string(n) +
               ",1,H,W] float32");
  }
  const size_t mh = static_cast<size_t>(masks->dims[masks->dims.size() - 2]);
  const size_t mw = static_cast<size_t>(masks->dims.back());
  const size_t mask_pixels = mh * mw, k = class_count_;
  const float threshold = contract_.mask_threshold;

  FrameInstances found;
  found.width = width;
  found.height = height;
  std::vector<float> low(mask_pixels * k, 0.0f);
  const float sx = static_cast<float>(width) / model_width, sy = static_cast<float>(height) / model_height;
  for (int64_t i = 0; i < n; ++i) {
    const int64_t label = labels->type == TensorType::int64 ? labels->as<int64_t>()[i] : labels->as<int32_t>()[i];
    if (label < 0 || label >= static_cast<int64_t>(contract_.classes.size())) {
      bad_output("detection " + std::to_string(i) + " has class " + std::to_string(label) + ", and the contract lists " +
                 std::to_string(contract_.classes.size()));
    }
    const float score = scores->as<float>()[i];
    const int32_t r = run_index_[static_cast<size_t>(label)];
    if (r < 0 || !(score >= contract_.score_threshold)) continue;
    const float* mask = masks->as<float>() + static_cast<size_t>(i) * mask_pixels;
    // Each pixel's confidence in the detection's class is the best
    // score x mask probability of the detections covering it.
    for (size_t p = 0; p < mask_pixels; ++p) {
      if (mask[p] >= threshold) {
        float& v = low[p * k + static_cast<size_t>(r)];
        v = std::max(v, std::min(score, 1.0f) * mask[p]);
      }
    }
    DetectedInstance det;
    det.class_index = static_cast<uint32_t>(r);
    det.class_id = run_ids_[static_cast<size_t>(r)];
    det.score = score;
    const float* b = boxes->as<float>() + i * 4;
    det.box = {b[0] * sx, b[1] * sy, b[2] * sx, b[3] * sy};
    cv::Mat soft(static_cast<int>(mh), static_cast<int>(mw), CV_32FC1, const_cast<float*>(mask));
    cv::Mat full;
    if (mw == width && mh == height) {
      full = soft;
    } else {
      cv::resize(soft, full, cv::Size(static_cast<int>(width), static_cast<int>(height)), 0, 0, cv::INTER_LINEAR);
    }
    det.mask.resize(static_cast<size_t>(width) * height);
    const float* f = full.ptr<float>();
    for (size_t p = 0; p < det.mask.size(); ++p) {
      det.mask[p] = f[p] >= threshold ? 1 : 0;
      det.pixels += det.mask[p];
    }
    found.instances.push_back(std::move(det));
  }
  // Covered pixels: the detections' confidences, the rest of the unit mass
  // spread evenly (what a detector leaves unsaid); if they overlap past 1,
  // scaled down. Uncovered pixels carry no information.
  for (size_t p = 0; p < mask_pixels; ++p) {
    float* v = low.data() + p * k;
    float sum = 0.0f;
    for (size_t c = 0; c < k; ++c) sum += v[c];
    if (sum <= 0.0f) continue;
    if (sum >= 1.0f) {
      for (size_t c = 0; c < k; ++c) v[c] /= sum;
    } else {
      const float rest = (1.0f - sum) / static_cast<float>(k);
      for (size_t c = 0; c < k; ++c) v[c] += rest;
    }
  }
  details_.instances = std::move(found);
  ClassConfidences conf;
  conf.width = width;
  conf.height = height;
  conf.classes = static_cast<uint32_t>(k);
  if (mw == width && mh == height) {
    conf.values = std::move(low);
    return conf;
  }
  conf.values.resize(static_cast<size_t>(width) * height * k);
  const cv::Mat src(static_cast<int>(mh), static_cast<int>(mw), CV_32FC(static_cast<int>(k)), low.data());
  cv::Mat dst(static_cast<int>(height), static_cast<int>(width), CV_32FC(static_cast<int>(k)), conf.values.data());
  // Nearest keeps covered and uncovered pixels apart (no partial sums).
  cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_NEAREST);
  return conf;
}

ClassConfidences OnnxSegmenter::segment(const Frame& frame, size_t /*position*/) {
  details_ = SegmentDetails{};
  const engine::Stopwatch prepare_clock;
  fill_inputs(frame);
  const uint32_t mw = contract_.size ? contract_.size->first : frame.width;
  const uint32_t mh = contract_.size ? contract_.size->second : frame.height;
  std::vector<TensorView> inputs;
  for (size_t i = 0; i < contract_.inputs.size(); ++i) {
    const ModelInput& in = contract_.inputs[i];
    TensorView t;
    t.name = in.name;
    t.type = TensorType::float32;
    t.dims = input_dims(in.layout, in.channels(), mh, mw);
    t.data = input_buffers_[i].data();
    t.bytes = input_buffers_[i].size() * sizeof(float);
    inputs.push_back(std::move(t));
  }
  const double prepare_ms = prepare_clock.elapsed_ms();
  const SidecarInferResult* result = nullptr;
  try {
    result = &sidecar_->infer(inputs);
  } catch (const SidecarError& e) {
    throw ScanError(e.what());
  }
  const engine::Stopwatch convert_clock;
  ClassConfidences conf = contract_.task == ModelTask::semantic
                              ? semantic_output(*result, frame.width, frame.height)
                              : instance_output(*result, frame.width, frame.height, mw, mh);
  details_.timings_ms = {{"inference", result->inference_ms},
                         {"ipc", result->ipc_ms()},
                         {"convert", prepare_ms + convert_clock.elapsed_ms()}};
  return conf;
}

}  // namespace semfuse::host
