#pragma once
// The model contract: the JSON file beside an ONNX model that says what its
// tensors mean, so any network a user trained can feed the fusion
// (docs/sidecar.md, "Model contract"). It declares
//   - the task: "semantic" (per-pixel class scores) or "instance" (boxes,
//     classes, scores and masks, Mask R-CNN style);
//   - the inputs: RGB, depth or RGB-D tensors, their size, layout, channel
//     order, scale, mean and std;
//   - the outputs and what they hold (logits or probabilities; or the four
//     detection tensors);
//   - the model's classes, each mapped to a class id of the run's ClassSet.
// Parsing checks everything it can without the model; a bad file is a
// ScanError naming the file and the field.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace semfuse::host {

enum class ModelTask { semantic, instance };
// How a tensor's axes are laid out; a leading N is a batch of one.
enum class TensorLayout { nchw, nhwc, chw, hwc };
enum class InputKind { rgb, depth, rgbd };

struct ModelInput {
  std::string name;  // the graph's input name
  InputKind kind = InputKind::rgb;
  TensorLayout layout = TensorLayout::nchw;
  bool bgr = false;  // colour channels in B, G, R order
  // value = (x / scale - mean[c]) / std[c]; x is the 0..255 colour value, or
  // depth in metres (0 where the sensor has none) with scale 1.
  float color_scale = 255.0f;
  std::vector<float> mean, std;  // per channel: 3 (rgb), 1 (depth), 4 (rgbd, depth last)
  uint32_t channels() const { return kind == InputKind::rgb ? 3 : kind == InputKind::depth ? 1 : 4; }
};

struct ModelClass {
  uint16_t id = 0;  // ClassSet id (nyu40 for the built-in sets); 0: none (background, void)
  std::string name;
};

struct ModelContract {
  std::filesystem::path file;  // where it was read from
  ModelTask task = ModelTask::semantic;
  std::vector<ModelInput> inputs;
  // The width and height the network takes; frames are resized to it.
  // Nothing: the frame's own size (a graph with free spatial axes).
  std::optional<std::pair<uint32_t, uint32_t>> size;
  std::vector<ModelClass> classes;  // by the model's class index (channel, or detection label)

  // semantic
  std::string scores_output;       // the graph's output name
  bool scores_are_logits = true;   // logits (softmaxed here) or probabilities
  TensorLayout scores_layout = TensorLayout::nchw;

  // instance
  std::string boxes_output, classes_output, scores_output_instances, masks_output;
  float score_threshold = 0.5f;  // detections below it are dropped
  float mask_threshold = 0.5f;   // a mask pixel is inside at or above it

  static ModelContract read(const std::filesystem::path& file);
  static ModelContract parse(const std::string& text, const std::filesystem::path& file);
};

// Where the contract of `model` is looked for: MODEL.json (the .onnx
// extension replaced), then MODEL.onnx.json.
std::filesystem::path find_model_contract(const std::filesystem::path& model);

const char* tensor_layout_name(TensorLayout layout);

}  // namespace semfuse::host
