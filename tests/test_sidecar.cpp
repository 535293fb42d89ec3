// The ONNX sidecar: the framed protocol, the child process (pipes, deadlines,
// exit status, no SIGPIPE), the client against a fake sidecar
// (tests/tools/fake_sidecar.cpp) including every failure (cannot start,
// exits before its hello, crashes mid-scan, hangs, answers a wrong shape or
// garbage), the model contract, the ONNX segmenter's conversions (softmax,
// class mapping, resize, instance masks), and, where Node and
// onnxruntime-node are installed (scripts/install-deps.sh), the real sidecar
// running torchvision FCN, DeepLabV3, LRASPP and Mask R-CNN graphs and the
// shipped models.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "engine/util/stopwatch.h"
#include "host/segmenters/class_scores.h"
#include "host/segmenters/confidence_resize.h"
#include "host/segmenters/model_contract.h"
#include "host/segmenters/onnx_segmenter.h"
#include "host/segmenters/segmenter_prefetcher.h"
#include "host/sidecar/child_process.h"
#include "host/sidecar/protocol.h"
#include "host/sidecar/sidecar_client.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using namespace host;
using namespace std::chrono_literals;

const fs::path kSource = SEMFUSE_SOURCE_DIR;
const std::string kFake = SEMFUSE_FAKE_SIDECAR;

Deadline in(std::chrono::milliseconds ms) { return std::chrono::steady_clock::now() + ms; }

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("semfuse-test-sidecar-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// A frame of w x h with a colour gradient and depth 1.5 m.
Frame test_frame(uint32_t w, uint32_t h, uint32_t index = 0) {
  Frame f;
  f.index = index;
  f.width = w;
  f.height = h;
  f.depth.assign(static_cast<size_t>(w) * h, 1500);
  f.rgba.resize(f.depth.size());
  for (uint32_t v = 0; v < h; ++v) {
    for (uint32_t u = 0; u < w; ++u) {
      const uint32_t r = u * 255 / w, g = v * 255 / h, b = 128;
      f.rgba[v * w + u] = r | (g << 8) | (b << 16) | (255u << 24);
    }
  }
  return f;
}

// Every pixel sums to 1 (or is all zero); returns how many are all zero.
size_t check_unit_sums(const ClassConfidences& c) {
  size_t empty = 0;
  for (size_t p = 0; p < c.pixel_count(); ++p) {
    double sum = 0;
    for (uint32_t k = 0; k < c.classes; ++k) {
      const float v = c.values[p * c.classes + k];
      EXPECT_GE(v, 0.0f);
      sum += v;
    }
    if (sum == 0.0) {
      ++empty;
    } else {
      EXPECT_NEAR(sum, 1.0, 1e-4) << "pixel " << p;
    }
  }
  return empty;
}

// A contract for the fake's output: `classes` nyu40 ids, logits NCHW.
std::string semantic_contract(const std::vector<int>& ids, const std::string& size = "[8, 6]") {
  std::string classes;
  for (int id : ids) classes += std::string(classes.empty() ? "" : ", ") + "{\"id\": " + std::to_string(id) + "}";
  return R"({"semfuse_model_contract": 1, "task": "semantic", "size": )" + size + R"(,
  "inputs": [{"name": "rgb", "kind": "rgb", "mean": [0.5, 0.5, 0.5], "std": [0.25, 0.25, 0.25]}],
  "outputs": {"scores": {"name": "logits", "kind": "logits", "layout": "NCHW"}},
  "classes": [)" + classes + "]}";
}

// A model file (the fake never opens it) with its contract beside it.
fs::path fake_model(const fs::path& dir, const std::string& contract) {
  write_text(dir / "model.onnx", "not read by the fake sidecar");
  write_text(dir / "model.json", contract);
  return dir / "model.onnx";
}

OnnxSegmenterOptions fake_options(std::vector<std::string> args, std::chrono::milliseconds infer_timeout = 10s) {
  OnnxSegmenterOptions o;
  o.sidecar.command = {kFake};
  for (auto& a : args) o.sidecar.command.push_back(a);
  o.sidecar.infer_timeout = infer_timeout;
  o.sidecar.start_timeout = 10s;
  return o;
}

// Runs `frames` frames through a SegmenterPrefetcher (as reconstruct does)
// and returns the error it gave, or "" when all went through.
std::string run_frames(Segmenter& segmenter, size_t frames, uint32_t w = 16, uint32_t h = 12) {
  size_t next = 0;
  SegmenterPrefetcher prefetcher(segmenter, [&]() -> std::optional<PositionedFrame> {
    if (next == frames) return std::nullopt;
    PositionedFrame p{test_frame(w, h, static_cast<uint32_t>(10 + next)), next};
    ++next;
    return p;
  }, 1);
  try {
    while (prefetcher.next()) {
    }
  } catch (const ScanError& e) {
    return e.what();
  }
  return "";
}

// --- protocol ---------------------------------------------------------------

TEST(SidecarProtocol, HeaderRoundTripAndRefusals) {
  SidecarHeader h;
  h.type = static_cast<uint16_t>(SidecarMessage::result);
  h.sequence = 77;
  h.json_bytes = 1234;
  h.data_bytes = 5'000'000'000ull >> 2;
  auto bytes = encode_sidecar_header(h);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(bytes.data()), 4), "SFSC");
  const SidecarHeader back = decode_sidecar_header(bytes.data());
  EXPECT_EQ(back.type, h.type);
  EXPECT_EQ(back.sequence, 77u);
  EXPECT_EQ(back.json_bytes, 1234u);
  EXPECT_EQ(back.data_bytes, h.data_bytes);

  auto bad = bytes;
  bad[0] = 'X';
  EXPECT_THROW(decode_sidecar_header(bad.data()), SidecarProtocolError);
  bad = bytes;
  bad[4] = 2;  // version 2
  try {
    decode_sidecar_header(bad.data());
    FAIL();
  } catch (const SidecarProtocolError& e) {
    EXPECT_NE(std::string(e.what()).find("protocol version 2"), std::string::npos);
  }
  h.json_bytes = kSidecarMaxJsonBytes + 1;
  bytes = encode_sidecar_header(h);
  EXPECT_THROW(decode_sidecar_header(bytes.data()), SidecarProtocolError);
  EXPECT_EQ(parse_tensor_type("int64"), TensorType::int64);
  EXPECT_EQ(tensor_element_bytes(TensorType::float16), 2u);
  EXPECT_THROW(parse_tensor_type("complex64"), SidecarProtocolError);
}

// What a result message's "outputs" may say (found by
// tests/fuzz/fuzz_sidecar_protocol): an offset that wraps past zero when
// added to the byte count, a shape whose element count overflows, and
// numbers that are not integers were taken as they came.
TEST(SidecarProtocol, TensorDescriptionsStayInsideTheData) {
  const std::vector<uint64_t> buffer(4, 0);  // 32 bytes, 8-byte aligned
  const auto* data = reinterpret_cast<const uint8_t*>(buffer.data());
  auto describe = [](const std::string& dims, const std::string& offset, const std::string& bytes) {
    return nlohmann::json::parse(R"([{"name": "x", "type": "float32", "dims": )" + dims + R"(, "offset": )" + offset +
                                 R"(, "bytes": )" + bytes + "}]");
  };
  const auto views = decode_sidecar_tensors(describe("[1, 2]", "8", "8"), data, 32);
  ASSERT_EQ(views.size(), 1u);
  EXPECT_EQ(views[0].data, data + 8);
  EXPECT_EQ(views[0].element_count(), 2u);
  auto refused = [&](const nlohmann::json& descriptions, const std::string& expect) {
    try {
      decode_sidecar_tensors(descriptions, data, 32);
      ADD_FAILURE() << "accepted: " << descriptions.dump();
    } catch (const SidecarProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  refused(describe("[4]", "18446744073709551608", "16"), "output 'x' outside its data");
  refused(describe("[4611686018427387904, 4]", "0", "0"), "more elements than memory holds");
  refused(describe("[2]", "8.18447e21", "8"), "\"offset\" holds 8.18447e+21, not a whole number");
  refused(describe("[2.5]", "0", "8"), "\"dims\" holds 2.5, not an integer");
  refused(describe("[-2]", "0", "8"), "negative size [-2]");
  refused(describe("[3]", "0", "8"), "8 bytes for [3] float32");
  refused(nlohmann::json::parse(R"([{"name": "x"}])"), "malformed output descriptions");
}

// --- child process ----------------------------------------------------------

TEST(ChildProcess, EchoesThroughPipesAndReportsExit) {
  ChildProcess cat({"cat"});
  std::vector<uint8_t> out(3 << 20), back(out.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<uint8_t>(i * 7);
  // Larger than any pipe buffer: writing all before reading would deadlock,
  // so write from a thread.
  std::thread writer([&] { cat.write_all(out.data(), out.size(), in(20s)); });
  cat.read_exact(back.data(), back.size(), in(20s));
  writer.join();
  EXPECT_EQ(out, back);
  EXPECT_EQ(cat.stop(1000ms), "exited with status 0");

  ChildProcess three({"sh", "-c", "echo something went wrong >&2; exit 3"});
  uint8_t byte;
  EXPECT_THROW(three.read_exact(&byte, 1, in(10s)), ChildProcessError);
  EXPECT_EQ(three.stop(1000ms), "exited with status 3");
  EXPECT_EQ(three.stderr_tail(), "something went wrong");
}

TEST(ChildProcess, StartFailureTimeoutAndKill) {
  try {
    ChildProcess missing({"/nonexistent/semfuse-no-such-program"});
    FAIL();
  } catch (const ChildProcessError& e) {
    EXPECT_EQ(e.kind(), ChildProcessError::Kind::start);
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  ChildProcess sleeper({"sleep", "30"});
  uint8_t byte;
  const engine::Stopwatch clock;
  try {
    sleeper.read_exact(&byte, 1, in(200ms));
    FAIL();
  } catch (const ChildProcessError& e) {
    EXPECT_EQ(e.kind(), ChildProcessError::Kind::timeout);
  }
  EXPECT_LT(clock.elapsed_ms(), 5000.0);
  // sleep ignores its closed stdin: stop() goes on to SIGTERM.
  EXPECT_EQ(sleeper.stop(100ms), "was killed by signal 15 (SIGTERM)");
  EXPECT_TRUE(sleeper.exited());
}

TEST(ChildProcess, WritingToAnExitedChildGivesAnErrorNotSigpipe) {
  ChildProcess gone({"true"});
  while (!gone.exited()) std::this_thread::sleep_for(5ms);
  std::vector<uint8_t> data(1 << 20);
  try {
    gone.write_all(data.data(), data.size(), in(5s));
    FAIL();
  } catch (const ChildProcessError& e) {
    EXPECT_EQ(e.kind(), ChildProcessError::Kind::closed);
  }
  // Still here: the signal did not end the test process.
  EXPECT_EQ(gone.stop(100ms), "exited with status 0");
}

TEST(ChildProcess, ChattyStderrDoesNotBlock) {
  // 1 MB on stderr before it echoes: we must drain stderr while we wait.
  ChildProcess chatty({"sh", "-c", "head -c 1000000 /dev/zero | tr '\\0' x >&2; echo done"});
  char text[5] = {};
  chatty.read_exact(text, 4, in(20s));
  EXPECT_STREQ(text, "done");
  EXPECT_EQ(chatty.stop(1000ms), "exited with status 0");
  EXPECT_LE(chatty.stderr_tail().size(), 4096u);
}

// --- contract ---------------------------------------------------------------

TEST(ModelContract, ParsesSemanticAndInstanceContracts) {
  const ModelContract s = ModelContract::parse(R"({"semfuse_model_contract": 1, "task": "semantic", "size": [320, 240],
    "inputs": [{"name": "rgb", "kind": "rgb", "layout": "NCHW", "channel_order": "BGR", "scale": 1,
                "mean": [104, 117, 123], "std": [1, 1, 1]},
               {"name": "depth", "kind": "depth", "mean": [2.0], "std": [1.5]}],
    "outputs": {"scores": {"name": "prob", "kind": "probabilities", "layout": "NHWC"}},
    "classes": [{"id": 0, "name": "background"}, {"id": 1, "name": "wall"}]})",
                                               "s.json");
  EXPECT_EQ(s.task, ModelTask::semantic);
  ASSERT_EQ(s.inputs.size(), 2u);
  EXPECT_TRUE(s.inputs[0].bgr);
  EXPECT_EQ(s.inputs[0].color_scale, 1.0f);
  EXPECT_EQ(s.inputs[1].kind, InputKind::depth);
  EXPECT_EQ(s.inputs[1].mean, std::vector<float>{2.0f});
  EXPECT_EQ(s.size, std::make_pair(320u, 240u));
  EXPECT_FALSE(s.scores_are_logits);
  EXPECT_EQ(s.scores_layout, TensorLayout::nhwc);
  EXPECT_EQ(s.classes[1].id, 1);

  const ModelContract i = ModelContract::parse(R"({"semfuse_model_contract": 1, "task": "instance",
    "inputs": [{"name": "image", "kind": "rgb", "layout": "CHW"}],
    "outputs": {"boxes": "b", "classes": "l", "scores": "s", "masks": "m"}, "score_threshold": 0.7,
    "classes": [{"id": 0}, {"id": 5, "name": "chair"}]})",
                                               "i.json");
  EXPECT_EQ(i.task, ModelTask::instance);
  EXPECT_FALSE(i.size.has_value());
  EXPECT_EQ(i.masks_output, "m");
  EXPECT_FLOAT_EQ(i.score_threshold, 0.7f);
  EXPECT_FLOAT_EQ(i.mask_threshold, 0.5f);
}

TEST(ModelContract, RefusesBadFilesNamingTheField) {
  const std::string inputs = R"("inputs": [{"name": "rgb", "kind": "rgb"}])";
  const std::string outputs = R"("outputs": {"scores": {"name": "x", "kind": "logits"}})";
  const std::string classes = R"("classes": [{"id": 1}])";
  auto refused = [](const std::string& text, const std::string& expect) {
    try {
      ModelContract::parse(text, "/models/m.json");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ScanError& e) {
      EXPECT_NE(std::string(e.what()).find("/models/m.json: "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  const std::string head = R"({"semfuse_model_contract": 1, "task": "semantic", )";
  refused("{", "not valid JSON");
  refused(R"({"task": "semantic"})", "semfuse_model_contract");
  refused(R"({"semfuse_model_contract": 1, "task": "panoptic", )" + inputs + "}", "panoptic");
  refused(head + outputs + ", " + classes + "}", "no \"inputs\"");
  refused(head + R"("inputs": [{"name": "rgb", "kind": "thermal"}], )" + outputs + ", " + classes + "}", "thermal");
  refused(head + R"("inputs": [{"name": "rgb", "kind": "rgb", "mean": [1, 2]}], )" + outputs + ", " + classes + "}",
          "\"mean\" must be an array of 3");
  refused(head + R"("inputs": [{"name": "rgb", "kind": "rgb", "std": [1, 0, 1]}], )" + outputs + ", " + classes + "}",
          "positive");
  refused(head + R"("inputs": [{"name": "d", "kind": "depth"}], )" + outputs + ", " + classes + "}", "colour image");
  refused(head + inputs + R"(, "size": [0, 10], )" + outputs + ", " + classes + "}", "\"size\"");
  refused(head + inputs + ", " + outputs + R"(, "classes": []})", "\"classes\"");
  refused(head + inputs + ", " + outputs + R"(, "classes": [{"id": -1}]})", "\"id\"");
  refused(head + inputs + R"(, "outputs": {"scores": {"name": "x", "kind": "votes"}}, )" + classes + "}", "votes");
  refused(head + inputs + R"(, "outputs": {"scores": {"name": "x", "kind": "logits", "layout": "CWH"}}, )" + classes +
              "}",
          "CWH");
  refused(R"({"semfuse_model_contract": 1, "task": "instance", )" + inputs + R"(, "outputs": {"boxes": "b"}, )" +
              classes + "}",
          "no \"classes\"");
  // Optional fields of the wrong type (found by tests/fuzz/fuzz_model_contract:
  // they threw the JSON library's type_error, naming neither file nor field).
  refused(R"({"semfuse_model_contract": "1", "task": "semantic"})", "\"semfuse_model_contract\" must be 1");
  refused(head + R"("inputs": [{"name": "rgb", "kind": "rgb", "layout": 5}], )" + outputs + ", " + classes + "}",
          "inputs[0] \"layout\" must be a string");
  refused(head + R"("inputs": [{"name": "rgb", "kind": "rgb", "channel_order": true}], )" + outputs + ", " + classes +
              "}",
          "inputs[0] \"channel_order\" must be a string");
  refused(head + inputs + R"(, "outputs": {"scores": {"name": "x", "kind": "logits", "layout": [1]}}, )" + classes +
              "}",
          "outputs.scores \"layout\" must be a string");
  refused(head + inputs + ", " + outputs + R"(, "classes": [{"id": 1, "name": 3}]})", "classes[0] \"name\" must be a string");
}

TEST(ModelContract, FoundBesideTheModel) {
  const fs::path dir = fresh_dir("contract");
  write_text(dir / "a.onnx", "");
  EXPECT_THROW(find_model_contract(dir / "a.onnx"), ScanError);
  write_text(dir / "a.onnx.json", "{}");
  EXPECT_EQ(find_model_contract(dir / "a.onnx"), dir / "a.onnx.json");
  write_text(dir / "a.json", "{}");
  EXPECT_EQ(find_model_contract(dir / "a.onnx"), dir / "a.json");
  fs::remove_all(dir);
}

TEST(ClassScores, FastExponentialMatchesStdExp) {
  for (float x = -90.0f; x <= 0.0f; x += 0.0137f) {
    const double want = std::exp(static_cast<double>(std::max(x, -87.0f)));
    ASSERT_NEAR(exp_nonpositive(x) / want, 1.0, 3e-7) << x;
  }
  EXPECT_FLOAT_EQ(exp_nonpositive(0.0f), 1.0f);
}

TEST(ClassScores, SoftmaxMappingAndLayouts) {
  // 2 pixels, 3 model classes: background (no run class), run 1, run 0.
  const std::vector<int32_t> run{-1, 1, 0};
  const std::vector<float> planar{0.0f, 5.0f,   // class 0
                                  2.0f, 1.0f,   // class 1
                                  1.0f, 1.0f};  // class 2
  std::vector<float> nhwc(6);
  for (size_t p = 0; p < 2; ++p) {
    for (size_t c = 0; c < 3; ++c) nhwc[p * 3 + c] = planar[c * 2 + p];
  }
  for (bool is_planar : {true, false}) {
    std::vector<float> out(4, 7.0f);
    EXPECT_TRUE(class_scores_to_confidences(is_planar ? planar.data() : nhwc.data(), 2, 3, is_planar, true, run, 2,
                                            out.data()));
    // Pixel 0: class 1 wins; e^0 : e^-1 between run classes 1 and 0.
    EXPECT_NEAR(out[1], 1.0 / (1.0 + std::exp(-1.0)), 1e-6);
    EXPECT_NEAR(out[0], std::exp(-1.0) / (1.0 + std::exp(-1.0)), 1e-6);
    // Pixel 1: the background wins: no information.
    EXPECT_EQ(out[2], 0.0f);
    EXPECT_EQ(out[3], 0.0f);
  }
  // Probabilities are taken as they are (negative ones as 0) and renormalised.
  const std::vector<float> probs{0.1f, 0.0f, 0.6f, 0.2f, -0.1f, 0.8f};
  std::vector<float> out(4);
  EXPECT_FALSE(class_scores_to_confidences(probs.data(), 2, 3, true, false, run, 2, out.data()));
  EXPECT_FLOAT_EQ(out[0], 0.0f);
  EXPECT_FLOAT_EQ(out[1], 1.0f);
  EXPECT_NEAR(out[2], 0.8f / 1.0f, 1e-6);
  EXPECT_NEAR(out[3], 0.2f / 1.0f, 1e-6);
  std::vector<float> bad = planar;
  bad[3] = std::nanf("");
  bad[1] = std::nanf("");
  bad[5] = std::nanf("");
  EXPECT_THROW(class_scores_to_confidences(bad.data(), 2, 3, true, true, run, 2, out.data()), std::domain_error);
}

TEST(ConfidenceResize, MatchesOpenCvBilinear) {
  // 20 channels, up by 4 (the shipped model's 40x30 to 160x120), down and
  // by odd factors.
  for (auto [sw, sh, dw, dh] : {std::array<int, 4>{40, 30, 160, 120}, {13, 7, 5, 9}, {9, 9, 9, 9}, {1, 1, 4, 3}}) {
    const int k = 20;
    std::vector<float> src(static_cast<size_t>(sw) * sh * k);
    for (size_t i = 0; i < src.size(); ++i) src[i] = static_cast<float>((i * 7919) % 1000) / 1000.0f;
    std::vector<float> ours(static_cast<size_t>(dw) * dh * k), theirs(ours.size());
    resize_confidences_bilinear(src.data(), sw, sh, ours.data(), dw, dh, k);
    const cv::Mat s(sh, sw, CV_32FC(k), src.data());
    cv::Mat d(dh, dw, CV_32FC(k), theirs.data());
    cv::resize(s, d, d.size(), 0, 0, cv::INTER_LINEAR);
    for (size_t i = 0; i < ours.size(); ++i) ASSERT_NEAR(ours[i], theirs[i], 2e-3) << sw << "x" << sh << " -> " << dw << "x" << dh;
  }
}

// --- the segmenter against the fake sidecar ---------------------------------

TEST(OnnxSegmenter, SoftmaxClassMappingAndResizeToTheColourImage) {
  const fs::path dir = fresh_dir("softmax");
  // Model classes: 0 background (no class), 1 wall, 2 chair (nyu40 5).
  const fs::path model = fake_model(dir, semantic_contract({0, 1, 5}));
  OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--classes", "3", "--size", "8x6"}));
  EXPECT_NE(seg.describe().find(model.string()), std::string::npos);
  // The frame is twice the output's size: the confidences come back at the
  // frame's (the colour image's) size.
  const Frame frame = test_frame(16, 12);
  const ClassConfidences c = seg.segment(frame, 0);
  ASSERT_EQ(c.width, 16u);
  ASSERT_EQ(c.height, 12u);
  ASSERT_EQ(c.classes, 20u);
  check_unit_sums(c);

  // The same output at the frame's own size, to check values exactly.
  fs::remove_all(dir / "same");
  fs::create_directories(dir / "same");
  const fs::path same = fake_model(dir / "same", semantic_contract({0, 1, 5}, "[16, 12]"));
  OnnxSegmenter exact(same, ClassSet::scannet20(), fake_options({"--classes", "3", "--size", "16x12"}));
  const ClassConfidences e = exact.segment(frame, 0);
  ASSERT_EQ(e.width, 16u);
  const size_t wall = *ClassSet::scannet20().index_of(1), chair = *ClassSet::scannet20().index_of(5);
  // Output pixel (u, v) has class (u + v) % 3 at logit 4. Where the winner
  // is the background there is no information; elsewhere the wall/chair
  // mass renormalised: e^4 / (e^4 + 1).
  const double top = std::exp(4.0) / (std::exp(4.0) + 1.0);
  size_t empty = check_unit_sums(e);
  size_t expected_empty = 0;
  for (uint32_t v = 0; v < 12; ++v) {
    for (uint32_t u = 0; u < 16; ++u) {
      const float* px = e.values.data() + (static_cast<size_t>(v) * 16 + u) * 20;
      const int cls = static_cast<int>((u + v) % 3);
      if (cls == 0) {
        ++expected_empty;
        EXPECT_EQ(std::accumulate(px, px + 20, 0.0f), 0.0f);
      } else {
        EXPECT_NEAR(px[cls == 1 ? wall : chair], top, 1e-5);
        EXPECT_NEAR(px[cls == 1 ? chair : wall], 1.0 - top, 1e-5);
      }
    }
  }
  EXPECT_EQ(empty, expected_empty);
  const SegmentDetails details = exact.take_details();
  ASSERT_EQ(details.timings_ms.size(), 3u);
  EXPECT_EQ(details.timings_ms[0].first, "inference");
  EXPECT_DOUBLE_EQ(details.timings_ms[0].second, 0.5);  // what the fake reported
  EXPECT_EQ(details.timings_ms[1].first, "ipc");
  EXPECT_EQ(details.timings_ms[2].first, "convert");
  EXPECT_TRUE(exact.take_details().timings_ms.empty());  // handed over once
  fs::remove_all(dir);
}

TEST(OnnxSegmenter, ContractAndModelMustAgree) {
  const fs::path dir = fresh_dir("agree");
  const fs::path model = fake_model(dir, semantic_contract({1, 2, 5}));
  try {
    OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--output", "scores"}));
    FAIL();
  } catch (const ScanError& e) {
    EXPECT_NE(std::string(e.what()).find("the contract names output 'logits', and the model has scores"),
              std::string::npos)
        << e.what();
  }
  try {
    OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--refuse-load"}));
    FAIL();
  } catch (const ScanError& e) {
    EXPECT_NE(std::string(e.what()).find(model.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("protobuf parsing failed"), std::string::npos) << e.what();
  }
  // No class of the model in the run's set.
  const fs::path other = fresh_dir("agree-other");
  const fs::path m2 = fake_model(other, semantic_contract({0, 22, 40}));
  EXPECT_THROW(OnnxSegmenter(m2, ClassSet::scannet20(), fake_options({})), ScanError);
  fs::remove_all(dir);
  fs::remove_all(other);
}

// --- failures: one clear error naming the model and the frame ----------------

TEST(OnnxSegmenterFailures, SidecarCannotStart) {
  const fs::path dir = fresh_dir("nostart");
  const fs::path model = fake_model(dir, semantic_contract({1, 2, 5}));
  OnnxSegmenterOptions o;
  o.sidecar.command = {"/nonexistent/node", "sidecar.mjs"};
  try {
    OnnxSegmenter seg(model, ClassSet::scannet20(), o);
    FAIL();
  } catch (const ScanError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(model.string() + ": cannot start the ONNX sidecar (/nonexistent/node sidecar.mjs)", 0), 0u) << m;
    EXPECT_NE(m.find("install Node.js"), std::string::npos) << m;
  }
  try {
    OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--exit-at-start", "3"}));
    FAIL();
  } catch (const ScanError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("stopped before its hello"), std::string::npos) << m;
    EXPECT_NE(m.find("exited with status 3"), std::string::npos) << m;
    EXPECT_NE(m.find("cannot load onnxruntime-node"), std::string::npos) << m;  // its stderr
  }
  fs::remove_all(dir);
}

TEST(OnnxSegmenterFailures, CrashMidScanNamesModelAndFrame) {
  const fs::path dir = fresh_dir("crash");
  const fs::path model = fake_model(dir, semantic_contract({1, 2, 5}));
  OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--crash-after", "3"}));
  const std::string error = run_frames(seg, 6);
  // Frames are numbered 10, 11, ...: the fourth (frame 13, position 3) crashes.
  EXPECT_EQ(error.rfind("onnx model " + model.string() + " (semantic), frame 13 (position 3): ", 0), 0u) << error;
  EXPECT_NE(error.find("killed by signal 6 (SIGABRT)"), std::string::npos) << error;
  EXPECT_NE(error.find("crashing at inference 3"), std::string::npos) << error;
  EXPECT_FALSE(seg.sidecar().running());  // reaped
  fs::remove_all(dir);
}

TEST(OnnxSegmenterFailures, TimeoutStopsTheSidecar) {
  const fs::path dir = fresh_dir("timeout");
  const fs::path model = fake_model(dir, semantic_contract({1, 2, 5}));
  OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--hang-after", "1"}, 300ms));
  const engine::Stopwatch clock;
  const std::string error = run_frames(seg, 4);
  EXPECT_LT(clock.elapsed_ms(), 10000.0);
  EXPECT_EQ(error.rfind("onnx model " + model.string() + " (semantic), frame 11 (position 1): ", 0), 0u) << error;
  EXPECT_NE(error.find("did not send the answer to run the model within 0.3 s; it was killed by signal 15 (SIGTERM)"), std::string::npos)
      << error;
  EXPECT_FALSE(seg.sidecar().running());
  fs::remove_all(dir);
}

TEST(OnnxSegmenterFailures, WrongOutputShape) {
  const fs::path dir = fresh_dir("shape");
  const fs::path model = fake_model(dir, semantic_contract({1, 2, 5}));
  OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--wrong-shape-after", "2"}));
  const std::string error = run_frames(seg, 4);
  EXPECT_EQ(error.rfind("onnx model " + model.string() + " (semantic), frame 12 (position 2): ", 0), 0u) << error;
  EXPECT_NE(error.find("output 'logits' has shape [1,4,6,8], expected NCHW with 3 classes"), std::string::npos)
      << error;
  fs::remove_all(dir);
}

TEST(OnnxSegmenterFailures, GarbageFromTheSidecar) {
  const fs::path dir = fresh_dir("garbage");
  const fs::path model = fake_model(dir, semantic_contract({1, 2, 5}));
  OnnxSegmenter seg(model, ClassSet::scannet20(), fake_options({"--garbage-after", "0"}));
  const std::string error = run_frames(seg, 2);
  EXPECT_EQ(error.rfind("onnx model " + model.string() + " (semantic), frame 10 (position 0): ", 0), 0u) << error;
  EXPECT_NE(error.find("sent a malformed message"), std::string::npos) << error;
  EXPECT_NE(error.find("bad magic"), std::string::npos) << error;
  fs::remove_all(dir);
}

// --- the real sidecar (Node + onnxruntime-node) ------------------------------

bool have_real_sidecar() {
  if (std::system("node --version > /dev/null 2>&1") != 0) return false;
  return fs::exists(kSource / "tools/sidecar/node_modules/onnxruntime-node/package.json");
}
#define REQUIRE_REAL_SIDECAR()                                                                      \
  if (!have_real_sidecar()) GTEST_SKIP() << "node or tools/sidecar/node_modules missing "        \
                                            "(scripts/install-deps.sh installs them)"

TEST(RealSidecar, TorchvisionSegmentationGraphsRun) {
  REQUIRE_REAL_SIDECAR();
  for (const char* name : {"fcn", "deeplabv3", "lraspp"}) {
    SCOPED_TRACE(name);
    const fs::path model = kSource / "tests/data/models" / (std::string(name) + ".onnx");
    OnnxSegmenter seg(model, ClassSet::scannet20());
    const Frame frame = test_frame(80, 60);
    const ClassConfidences c = seg.segment(frame, 0);
    EXPECT_EQ(c.width, 80u);
    EXPECT_EQ(c.height, 60u);
    EXPECT_EQ(c.classes, 20u);
    const size_t empty = check_unit_sums(c);
    EXPECT_LT(empty, c.pixel_count());  // random weights, but not all "other"
    const SegmentDetails d = seg.take_details();
    ASSERT_EQ(d.timings_ms.size(), 3u);
    EXPECT_GT(d.timings_ms[0].second, 0.0);  // inference took time
  }
}

TEST(RealSidecar, TorchvisionMaskRcnnGraphRuns) {
  REQUIRE_REAL_SIDECAR();
  const fs::path model = kSource / "tests/data/models/maskrcnn.onnx";
  OnnxSegmenter seg(model, ClassSet::scannet20());
  const Frame frame = test_frame(96, 72);
  const ClassConfidences c = seg.segment(frame, 0);
  EXPECT_EQ(c.width, 96u);
  EXPECT_EQ(c.height, 72u);
  const size_t empty = check_unit_sums(c);
  SegmentDetails d = seg.take_details();
  ASSERT_TRUE(d.instances.has_value());
  const FrameInstances& found = *d.instances;
  EXPECT_EQ(found.width, 96u);
  EXPECT_EQ(found.height, 72u);
  size_t covered = 0;
  std::vector<uint8_t> any(c.pixel_count(), 0);
  for (const DetectedInstance& inst : found.instances) {
    EXPECT_EQ(inst.mask.size(), c.pixel_count());
    EXPECT_EQ(ClassSet::scannet20()[inst.class_index].id, inst.class_id);
    EXPECT_NE(inst.class_id, 1);  // wall and floor are not instance classes
    EXPECT_NE(inst.class_id, 2);
    EXPECT_GE(inst.score, 0.0f);
    EXPECT_LE(inst.box[0], inst.box[2]);
    EXPECT_LE(inst.box[2], 96.5f);  // scaled from the model's 64x48 to the frame
    for (size_t p = 0; p < any.size(); ++p) any[p] |= inst.mask[p];
  }
  for (uint8_t a : any) covered += a;
  // The committed graph's random weights give detections everywhere (its
  // contract accepts every score): covered pixels carry information, the
  // rest none. The two differ only at mask borders (confidences are resized
  // by nearest sample, the instance masks bilinearly before the threshold).
  EXPECT_GT(found.instances.size(), 0u);
  const size_t informative = c.pixel_count() - empty;
  EXPECT_GT(informative, 0u);
  EXPECT_NEAR(static_cast<double>(informative), static_cast<double>(covered), 0.1 * c.pixel_count());
}

TEST(RealSidecar, ShippedModelsRun) {
  REQUIRE_REAL_SIDECAR();
  // The RGB-D model takes both inputs from one frame; its 40x30 logits come
  // back at the frame's size, and a room-like frame is not all "other".
  OnnxSegmenter semantic(kSource / "tools/models/rdfnet_lite.onnx", ClassSet::scannet20());
  EXPECT_EQ(semantic.contract().inputs.size(), 2u);
  const Frame frame = test_frame(320, 240);
  const ClassConfidences c = semantic.segment(frame, 0);
  EXPECT_EQ(c.width, 320u);
  EXPECT_EQ(c.height, 240u);
  EXPECT_LT(check_unit_sums(c), c.pixel_count());
  OnnxSegmenter instances(kSource / "tools/models/maskrcnn_lite.onnx", ClassSet::scannet20());
  const ClassConfidences m = instances.segment(frame, 0);
  EXPECT_EQ(m.width, 320u);
  check_unit_sums(m);
  const SegmentDetails d = instances.take_details();
  ASSERT_TRUE(d.instances.has_value());
  EXPECT_EQ(d.instances->width, 320u);
}

}  // namespace
}  // namespace semfuse::test
