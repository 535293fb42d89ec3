#pragma once
// `--semantics onnx:MODEL.onnx`: a user's ONNX network, run by the sidecar
// process (host/sidecar) under the model contract beside it
// (model_contract.h). Per frame: the colour (and depth) image resized and
// normalised into the contract's input tensors, one inference, and the
// outputs turned into the run's class confidences at the colour image's
// resolution:
//   semantic: logits softmaxed (or probabilities taken as they are), the
//     model's classes summed into the run's classes, resized bilinearly;
//   instance: per-pixel confidences from the masks and scores (below), and
//     the detections kept as FrameInstances (take_details()).
// Every problem (the sidecar dies, hangs, answers with a wrong shape) is a
// ScanError naming the model; the prefetcher adds the frame.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "host/segmenters/model_contract.h"
#include "host/segmenters/segmenter.h"
#include "host/semantics/class_set.h"
#include "host/sidecar/sidecar_client.h"

namespace semfuse::host {

struct OnnxSegmenterOptions {
  SidecarOptions sidecar;
  std::filesystem::path contract;  // empty: find_model_contract(model)
};

class OnnxSegmenter : public Segmenter {
 public:
  // Reads the contract, starts the sidecar and loads the model; throws
  // ScanError naming the model for any failure.
  OnnxSegmenter(const std::filesystem::path& model, const ClassSet& classes, OnnxSegmenterOptions options = {});
  ~OnnxSegmenter() override;

  std::string describe() const override;
  ClassConfidences segment(const Frame& frame, size_t position) override;
  SegmentDetails take_details() override;

  const ModelContract& contract() const { return contract_; }
  const SidecarClient& sidecar() const { return *sidecar_; }

 private:
  void fill_inputs(const Frame& frame);
  ClassConfidences semantic_output(const SidecarInferResult& result, uint32_t width, uint32_t height);
  ClassConfidences instance_output(const SidecarInferResult& result, uint32_t width, uint32_t height,
                                   uint32_t model_width, uint32_t model_height);
  [[noreturn]] void bad_output(const std::string& what) const;

  std::filesystem::path model_;
  ModelContract contract_;
  size_t class_count_ = 0;                  // the run's classes
  std::vector<int32_t> run_index_;          // model class -> run class index, -1: none
  std::vector<uint16_t> run_ids_;           // run class index -> ClassSet id
  std::unique_ptr<SidecarClient> sidecar_;
  std::vector<std::vector<float>> input_buffers_;  // one per contract input, reused
  SegmentDetails details_;
};

}  // namespace semfuse::host
