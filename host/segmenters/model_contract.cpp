#include "host/segmenters/model_contract.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "host/scan/scan_source.h"

namespace semfuse::host {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

[[noreturn]] void bad(const fs::path& file, const std::string& what) {
  throw ScanError(file.string() + ": " + what);
}

const json& field(const json& object, const char* key, const fs::path& file, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) bad(file, where + " has no \"" + key + "\"");
  return object.at(key);
}

std::string text_field(const json& object, const char* key, const fs::path& file, const std::string& where) {
  const json& v = field(object, key, file, where);
  if (!v.is_string() || v.get<std::string>().empty()) bad(file, where + " \"" + key + "\" must be a non-empty string");
  return v.get<std::string>();
}

// An optional text field: `fallback` where it is absent. json::value would
// throw the library's own type_error, naming neither the file nor the field.
std::string optional_text(const json& object, const char* key, const std::string& fallback, const fs::path& file,
                          const std::string& where) {
  if (!object.contains(key)) return fallback;
  const json& v = object.at(key);
  if (!v.is_string()) bad(file, where + " \"" + key + "\" must be a string");
  return v.get<std::string>();
}

TensorLayout parse_layout(const std::string& text, const fs::path& file, const std::string& where) {
  if (text == "NCHW") return TensorLayout::nchw;
  if (text == "NHWC") return TensorLayout::nhwc;
  if (text == "CHW") return TensorLayout::chw;
  if (text == "HWC") return TensorLayout::hwc;
  bad(file, where + " layout \"" + text + "\" is not NCHW, NHWC, CHW or HWC");
}

std::vector<float> floats(const json& object, const char* key, size_t count, float fallback, const fs::path& file,
                          const std::string& where) {
  if (!object.contains(key)) return std::vector<float>(count, fallback);
  const json& v = object.at(key);
  if (!v.is_array() || v.size() != count) {
    bad(file, where + " \"" + key + "\" must be an array of " + std::to_string(count) + " numbers");
  }
  std::vector<float> out;
  for (const json& x : v) {
    if (!x.is_number()) bad(file, where + " \"" + key + "\" must hold numbers");
    out.push_back(x.get<float>());
  }
  return out;
}

float threshold(const json& root, const char* key, float fallback, const fs::path& file) {
  if (!root.contains(key)) return fallback;
  const json& v = root.at(key);
  if (!v.is_number() || v.get<double>() < 0.0 || v.get<double>() > 1.0) bad(file, std::string("\"") + key + "\" must be in [0, 1]");
  return v.get<float>();
}

ModelInput parse_input(const json& j, size_t i, const fs::path& file) {
  const std::string where = "inputs[" + std::to_string(i) + "]";
  ModelInput in;
  in.name = text_field(j, "name", file, where);
  const std::string kind = text_field(j, "kind", file, where);
  if (kind == "rgb") {
    in.kind = InputKind::rgb;
  } else if (kind == "depth") {
    in.kind = InputKind::depth;
  } else if (kind == "rgbd") {
    in.kind = InputKind::rgbd;
  } else {
    bad(file, where + " kind \"" + kind + "\" is not rgb, depth or rgbd");
  }
  in.layout = parse_layout(optional_text(j, "layout", "NCHW", file, where), file, where);
  const std::string order = optional_text(j, "channel_order", "RGB", file, where);
  if (order != "RGB" && order != "BGR") bad(file, where + " channel_order \"" + order + "\" is not RGB or BGR");
  in.bgr = order == "BGR";
  if (j.contains("scale")) {
    if (!j["scale"].is_number() || !(j["scale"].get<double>() > 0)) bad(file, where + " \"scale\" must be a positive number");
    in.color_scale = j["scale"].get<float>();
  }
  in.mean = floats(j, "mean", in.channels(), 0.0f, file, where);
  in.std = floats(j, "std", in.channels(), 1.0f, file, where);
  for (float s : in.std) {
    if (!(s > 0.0f)) bad(file, where + " \"std\" values must be positive");
  }
  return in;
}

}  // namespace

const char* tensor_layout_name(TensorLayout layout) {
  switch (layout) {
    case TensorLayout::nchw: return "NCHW";
    case TensorLayout::nhwc: return "NHWC";
    case TensorLayout::chw: return "CHW";
    case TensorLayout::hwc: return "HWC";
  }
  return "?";
}

fs::path find_model_contract(const fs::path& model) {
  fs::path beside = model;
  beside.replace_extension(".json");
  std::error_code ec;
  if (fs::is_regular_file(beside, ec)) return beside;
  fs::path appended = model;
  appended += ".json";
  if (fs::is_regular_file(appended, ec)) return appended;
  throw ScanError(model.string() + ": no model contract beside it (looked for " + beside.filename().string() +
                  " and " + appended.filename().string() + "; docs/sidecar.md describes the file)");
}

ModelContract ModelContract::read(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScanError(file.string() + ": cannot read the model contract");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), file);
}

ModelContract ModelContract::parse(const std::string& text, const fs::path& file) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    bad(file, std::string("not valid JSON: ") + e.what());
  }
  if (!root.is_object()) bad(file, "the model contract must be a JSON object");
  const auto version = root.find("semfuse_model_contract");
  if (version == root.end() || !version->is_number() || *version != 1) {
    bad(file, "\"semfuse_model_contract\" must be 1 (the contract format version)");
  }
  ModelContract c;
  c.file = file;
  const std::string task = text_field(root, "task", file, "the contract");
  if (task == "semantic") {
    c.task = ModelTask::semantic;
  } else if (task == "instance") {
    c.task = ModelTask::instance;
  } else {
    bad(file, "task \"" + task + "\" is not semantic or instance");
  }

  const json& inputs = field(root, "inputs", file, "the contract");
  if (!inputs.is_array() || inputs.empty()) bad(file, "\"inputs\" must be a non-empty array");
  for (size_t i = 0; i < inputs.size(); ++i) c.inputs.push_back(parse_input(inputs[i], i, file));
  bool has_color = false;
  for (const ModelInput& in : c.inputs) has_color = has_color || in.kind != InputKind::depth;
  if (!has_color) bad(file, "no input takes the colour image (kind rgb or rgbd)");
  if (c.task == ModelTask::instance && c.inputs.size() != 1) bad(file, "an instance model takes one input");

  if (root.contains("size") && !root["size"].is_null()) {
    const json& s = root["size"];
    if (!s.is_array() || s.size() != 2 || !s[0].is_number_unsigned() || !s[1].is_number_unsigned() ||
        s[0].get<uint32_t>() == 0 || s[1].get<uint32_t>() == 0 || s[0].get<uint32_t>() > 8192 ||
        s[1].get<uint32_t>() > 8192) {
      bad(file, "\"size\" must be [width, height], each 1 .. 8192, or null");
    }
    c.size = std::make_pair(s[0].get<uint32_t>(), s[1].get<uint32_t>());
  }

  const json& classes = field(root, "classes", file, "the contract");
  if (!classes.is_array() || classes.empty()) bad(file, "\"classes\" must be a non-empty array");
  for (size_t i = 0; i < classes.size(); ++i) {
    const std::string where = "classes[" + std::to_string(i) + "]";
    const json& id = field(classes[i], "id", file, where);
    if (!id.is_number_unsigned() || id.get<uint64_t>() > 65535) bad(file, where + " \"id\" must be 0 .. 65535");
    c.classes.push_back({id.get<uint16_t>(), optional_text(classes[i], "name", "", file, where)});
  }

  const json& outputs = field(root, "outputs", file, "the contract");
  if (!outputs.is_object()) bad(file, "\"outputs\" must be an object");
  if (c.task == ModelTask::semantic) {
    const json& scores = field(outputs, "scores", file, "outputs");
    c.scores_output = text_field(scores, "name", file, "outputs.scores");
    const std::string kind = text_field(scores, "kind", file, "outputs.scores");
    if (kind != "logits" && kind != "probabilities") bad(file, "outputs.scores kind \"" + kind + "\" is not logits or probabilities");
    c.scores_are_logits = kind == "logits";
    const std::string layout = optional_text(scores, "layout", "NCHW", file, "outputs.scores");
    c.scores_layout = parse_layout(layout, file, "outputs.scores");
  } else {
    c.boxes_output = text_field(outputs, "boxes", file, "outputs");
    c.classes_output = text_field(outputs, "classes", file, "outputs");
    c.scores_output_instances = text_field(outputs, "scores", file, "outputs");
    c.masks_output = text_field(outputs, "masks", file, "outputs");
    c.score_threshold = threshold(root, "score_threshold", 0.5f, file);
    c.mask_threshold = threshold(root, "mask_threshold", 0.5f, file);
  }
  return c;
}

}  // namespace semfuse::host
