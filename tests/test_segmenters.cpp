// Per-frame 2D class-confidence sources: the .npy reader and npy/png
// sources (layouts, dtypes, logits, every error), ground-truth labels
// one-hot, the simulated segmenter (determinism, error structure, its 2D
// mIoU on a synthetic scan), the one-frame-ahead prefetcher, and the map
// from confidence pixels to depth pixels.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "host/scan/frame_prefetcher.h"
#include "host/scan/pixel_budget.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/confusion_matrix.h"
#include "host/segmenters/file_segmenters.h"
#include "host/segmenters/ground_truth_segmenter.h"
#include "host/segmenters/npy_file.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/segmenters/segmenter_prefetcher.h"
#include "host/segmenters/simulated_segmenter.h"
#include "host/synth/synthetic_scan.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

namespace fs = std::filesystem;
using host::ClassConfidences;
using host::ClassSet;
using host::Frame;
using host::ScanError;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("semfuse-test-seg-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_bytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                             static_cast<std::streamsize>(bytes.size()));
}

// An .npy file as np.save lays it out: magic, version, header length, the
// header dict padded with spaces to a multiple of 64 bytes and ended by a
// newline, then the data.
std::vector<uint8_t> npy_bytes(const std::string& header_dict, const std::vector<uint8_t>& data, int major = 1) {
  const size_t prefix = major == 1 ? 10 : 12;
  std::string header = header_dict;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', static_cast<uint8_t>(major), 0};
  const size_t length = header.size();
  out.push_back(static_cast<uint8_t>(length & 0xff));
  out.push_back(static_cast<uint8_t>(length >> 8));
  if (major != 1) {
    out.push_back(0);
    out.push_back(0);
  }
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::string dict(const std::string& descr, const std::string& shape, bool fortran = false) {
  return "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") + ", 'shape': " + shape + ", }";
}

template <typename T>
std::vector<uint8_t> raw(const std::vector<T>& values) {
  std::vector<uint8_t> out(values.size() * sizeof(T));
  std::memcpy(out.data(), values.data(), out.size());
  return out;
}

// float32 -> binary16, round to nearest even, for values representable
// without subnormals (the test values are).
uint16_t to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint32_t sign = (x >> 16) & 0x8000u;
  const int exponent = static_cast<int>((x >> 23) & 0xff) - 127 + 15;
  uint32_t mantissa = x & 0x7fffffu;
  if ((x & 0x7fffffffu) == 0) return static_cast<uint16_t>(sign);
  uint32_t half = sign | (static_cast<uint32_t>(exponent) << 10) | (mantissa >> 13);
  const uint32_t rest = mantissa & 0x1fffu;
  if (rest > 0x1000u || (rest == 0x1000u && (half & 1))) ++half;
  return static_cast<uint16_t>(half);
}

ClassSet three_classes() {
  return ClassSet("test3", {{1, "wall", {0, 0, 0}}, {5, "chair", {0, 0, 0}}, {6, "sofa", {0, 0, 0}}});
}

// Confidences of a 3-class, 4x2 image, pixel (u, v) class c: distinct
// probabilities per pixel that sum to one.
float probability(uint32_t u, uint32_t v, uint32_t c) {
  const float w[3] = {1.0f + u, 2.0f + v, 0.5f + 0.3f * (u + v)};
  return w[c] / (w[0] + w[1] + w[2]);
}

// --- .npy files ------------------------------------------------------------

TEST(Npy, ReadsWhatNumPyWrites) {
  // np.save of (np.arange(24, dtype=np.float16).reshape(2, 3, 4) / 32) by NumPy 1.24.
  const std::string hex =
      "934e554d5059010076007b276465736372273a20273c6632272c2027666f727472616e5f6f72646572273a2046616c73652c202773686170"
      "65273a2028322c20332c2034292c207d20202020202020202020202020202020202020202020202020202020202020202020202020202020"
      "2020202020202020202020202020200a00000028002c002e003000310032003300348034003580350036803600378037003840388038c038"
      "003940398039c039";
  std::vector<uint8_t> bytes;
  for (size_t i = 0; i + 1 < hex.size(); i += 2) bytes.push_back(static_cast<uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  const host::NpyArray a = host::parse_npy(bytes, "numpy.npy");
  EXPECT_EQ(a.descr, "<f2");
  EXPECT_EQ(a.shape, (std::vector<uint64_t>{2, 3, 4}));
  ASSERT_EQ(a.values.size(), 24u);
  for (size_t i = 0; i < 24; ++i) EXPECT_EQ(a.values[i], static_cast<float>(i) / 32.0f) << i;
  // Our own writer for the tests lays the file out the same way.
  std::vector<uint16_t> halves;
  for (int i = 0; i < 24; ++i) halves.push_back(to_half(static_cast<float>(i) / 32.0f));
  EXPECT_EQ(npy_bytes(dict("<f2", "(2, 3, 4)"), raw(halves)), bytes);
}

TEST(Npy, HalfFloats) {
  EXPECT_EQ(host::half_to_float(0x3c00), 1.0f);
  EXPECT_EQ(host::half_to_float(0xc000), -2.0f);
  EXPECT_EQ(host::half_to_float(0x7bff), 65504.0f);
  EXPECT_EQ(host::half_to_float(0x0001), std::ldexp(1.0f, -24));  // smallest subnormal
  EXPECT_EQ(host::half_to_float(0x03ff), std::ldexp(1023.0f, -24));
  EXPECT_TRUE(std::isinf(host::half_to_float(0x7c00)));
  EXPECT_TRUE(std::isnan(host::half_to_float(0x7e00)));
  EXPECT_TRUE(std::signbit(host::half_to_float(0x8000)));
}

TEST(Npy, VersionsTwoAndThreeAndFloat64) {
  const std::vector<float> v = {0.25f, 0.5f, 0.75f, 1.0f};
  for (int major : {2, 3}) {
    const host::NpyArray a = host::parse_npy(npy_bytes(dict("<f4", "(4,)"), raw(v), major), "v.npy");
    EXPECT_EQ(a.values, v);
  }
  const std::vector<double> d = {0.25, 0.5, 0.75, 1.0};
  EXPECT_EQ(host::parse_npy(npy_bytes(dict("<f8", "(2, 2)"), raw(d)), "d.npy").values, v);
}

void expect_npy_error(const std::vector<uint8_t>& bytes, const std::string& fragment) {
  try {
    host::parse_npy(bytes, "bad.npy");
    ADD_FAILURE() << "no error; expected one containing '" << fragment << "'";
  } catch (const ScanError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("bad.npy: ", 0), 0u) << m;
    EXPECT_NE(m.find(fragment), std::string::npos) << m;
  }
}

TEST(Npy, EveryMalformedFileIsOneClearError) {
  const std::vector<float> four(4, 0.25f);
  expect_npy_error({'P', 'K', 3, 4, 0, 0, 0, 0, 0, 0, 0}, "not a NumPy .npy file");
  std::vector<uint8_t> v9 = npy_bytes(dict("<f4", "(4,)"), raw(four));
  v9[6] = 9;
  expect_npy_error(v9, "version 9.0 is not supported");
  std::vector<uint8_t> short_header = npy_bytes(dict("<f4", "(4,)"), raw(four));
  short_header.resize(40);
  expect_npy_error(short_header, "truncated .npy header");
  expect_npy_error(npy_bytes("{'descr': '<f4', 'shape': (4,), }", raw(four)), "has no 'fortran_order'");
  expect_npy_error(npy_bytes("{'descr': '<f4' 'fortran_order': False}", raw(four)), "malformed .npy header");
  expect_npy_error(npy_bytes("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (4,), }", raw(four)),
                   "malformed .npy header");
  expect_npy_error(npy_bytes(dict("<i4", "(4,)"), raw(four)), "dtype <i4 is not supported");
  expect_npy_error(npy_bytes(dict("|u1", "(16,)"), raw(four)), "dtype |u1 is not supported");
  expect_npy_error(npy_bytes(dict(">f4", "(4,)"), raw(four)), "big-endian");
  expect_npy_error(npy_bytes(dict("<f4", "(2, 2)", true), raw(four)), "Fortran-order");
  expect_npy_error(npy_bytes(dict("<f4", "(5,)"), raw(four)), "truncated: the shape needs 20 bytes of data, the file holds 16");
  expect_npy_error(npy_bytes(dict("<f4", "(3,)"), raw(four)), "trailing bytes");
}

// --- npy and png sources -------------------------------------------------

Frame frame_numbered(uint32_t index) {
  Frame f;
  f.index = index;
  return f;
}

void expect_probabilities(const ClassConfidences& c) {
  ASSERT_EQ(c.width, 4u);
  ASSERT_EQ(c.height, 2u);
  ASSERT_EQ(c.classes, 3u);
  for (uint32_t v = 0; v < 2; ++v) {
    for (uint32_t u = 0; u < 4; ++u) {
      for (uint32_t k = 0; k < 3; ++k) EXPECT_NEAR(c.pixel(u, v)[k], probability(u, v, k), 1e-3) << u << "," << v;
    }
  }
}

TEST(NpySource, Float32ChannelsFirstAndFloat16ChannelsLast) {
  const fs::path dir = fresh_dir("npy-layouts");
  std::vector<float> chw, hwc;
  std::vector<uint16_t> hwc_half;
  for (uint32_t k = 0; k < 3; ++k)
    for (uint32_t v = 0; v < 2; ++v)
      for (uint32_t u = 0; u < 4; ++u) chw.push_back(probability(u, v, k));
  for (uint32_t v = 0; v < 2; ++v)
    for (uint32_t u = 0; u < 4; ++u)
      for (uint32_t k = 0; k < 3; ++k) {
        hwc.push_back(probability(u, v, k));
        hwc_half.push_back(to_half(probability(u, v, k)));
      }
  write_bytes(dir / "0.npy", npy_bytes(dict("<f4", "(3, 2, 4)"), raw(chw)));
  write_bytes(dir / "1.npy", npy_bytes(dict("<f2", "(2, 4, 3)"), raw(hwc_half)));
  write_bytes(dir / "2.npy", npy_bytes(dict("<f4", "(1, 3, 2, 4)"), raw(chw)));  // a batch of one
  write_bytes(dir / "3.npy", npy_bytes(dict("<f4", "(1, 2, 4, 3)"), raw(hwc)));
  host::NpySegmenter source(dir, three_classes(), false);
  EXPECT_EQ(source.describe(), "npy:" + dir.string());
  for (uint32_t i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    expect_probabilities(source.segment(frame_numbered(i), i));
  }
  // float32 is exact, the pixel-major layout exactly as documented.
  const ClassConfidences c = source.segment(frame_numbered(0), 0);
  EXPECT_FLOAT_EQ(c.values[(1 * 4 + 2) * 3 + 1], probability(2, 1, 1));
}

TEST(NpySource, LogitsGoThroughASoftmax) {
  const fs::path dir = fresh_dir("npy-logits");
  std::vector<float> logits;  // HxWxC, 1x2 pixels, 3 classes
  const float l[2][3] = {{2.0f, -1.0f, 0.5f}, {100.0f, 101.0f, 99.0f}};
  for (auto& p : l)
    for (float x : p) logits.push_back(x);
  write_bytes(dir / "7.npy", npy_bytes(dict("<f4", "(1, 2, 3)"), raw(logits)));
  host::NpySegmenter source(dir, three_classes(), true);
  const ClassConfidences c = source.segment(frame_numbered(7), 0);
  for (int p = 0; p < 2; ++p) {
    double sum = 0;
    for (float x : l[p]) sum += std::exp(x - l[p][1]);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(c.values[p * 3 + k], std::exp(l[p][k] - l[p][1]) / sum, 1e-6);
  }
  // The same file read as probabilities is refused, with the hint.
  host::NpySegmenter as_probabilities(dir, three_classes(), false);
  try {
    as_probabilities.segment(frame_numbered(7), 0);
    ADD_FAILURE() << "logits accepted as probabilities";
  } catch (const ScanError& e) {
    EXPECT_NE(std::string(e.what()).find("not a probability"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("npy-logits"), std::string::npos) << e.what();
  }
}

TEST(NpySource, PixelsAreNormalisedAndZeroMeansNoInformation) {
  const fs::path dir = fresh_dir("npy-normalise");
  const std::vector<float> hwc = {0.2f, 0.2f, 0.4f, 0, 0, 0};  // 1x2 pixels
  write_bytes(dir / "0.npy", npy_bytes(dict("<f4", "(1, 2, 3)"), raw(hwc)));
  const ClassConfidences c = host::NpySegmenter(dir, three_classes(), false).segment(frame_numbered(0), 0);
  EXPECT_FLOAT_EQ(c.values[0], 0.25f);
  EXPECT_FLOAT_EQ(c.values[2], 0.5f);
  EXPECT_EQ(host::argmax_class(c, 0), 2u);
  EXPECT_EQ(host::argmax_class(c, 1), std::nullopt);
  EXPECT_EQ(c.values[3] + c.values[4] + c.values[5], 0.0f);
}

TEST(NpySource, FrameNumberFirstThenPosition) {
  const fs::path dir = fresh_dir("npy-naming");
  const std::vector<float> one = {1, 0, 0}, two = {0, 1, 0};
  write_bytes(dir / "40.npy", npy_bytes(dict("<f4", "(1, 1, 3)"), raw(one)));
  write_bytes(dir / "3.npy", npy_bytes(dict("<f4", "(1, 1, 3)"), raw(two)));
  host::NpySegmenter source(dir, three_classes(), false);
  EXPECT_EQ(host::argmax_class(source.segment(frame_numbered(40), 3), 0), 0u);  // 40.npy wins over 3.npy
  EXPECT_EQ(host::argmax_class(source.segment(frame_numbered(30), 3), 0), 1u);  // no 30.npy: position 3
  try {
    source.segment(frame_numbered(50), 5);
    ADD_FAILURE() << "missing file accepted";
  } catch (const ScanError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((dir / "50.npy").string() + ": no such file (frame 50"), std::string::npos) << m;
    EXPECT_NE(m.find((dir / "5.npy").string()), std::string::npos) << m;
  }
}

void expect_source_error(host::Segmenter& s, uint32_t frame, const std::string& file, const std::string& fragment) {
  try {
    s.segment(frame_numbered(frame), frame);
    ADD_FAILURE() << file << ": no error; expected '" << fragment << "'";
  } catch (const ScanError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(file + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(fragment), std::string::npos) << m;
  }
}

TEST(NpySource, EveryBadArrayIsOneClearError) {
  const fs::path dir = fresh_dir("npy-errors");
  auto put = [&](int i, const std::string& d, const std::vector<uint8_t>& data) {
    write_bytes(dir / (std::to_string(i) + ".npy"), npy_bytes(d, data));
  };
  put(0, dict("<f4", "(2, 4)"), raw(std::vector<float>(8, 0.5f)));
  put(1, dict("<f4", "(3, 2, 3)"), raw(std::vector<float>(18, 0.3f)));
  put(2, dict("<f4", "(4, 2, 2)"), raw(std::vector<float>(16, 0.25f)));
  put(3, dict("<i8", "(3, 1, 1)"), raw(std::vector<int64_t>(3, 1)));
  put(4, dict("<f4", "(2, 3, 2, 2)"), raw(std::vector<float>(24, 0.3f)));
  put(5, dict("<f4", "(1, 1, 3)"), raw(std::vector<float>{0.5f, NAN, 0.5f}));
  write_bytes(dir / "6.npy", {'n', 'o', 't'});
  put(7, dict("<f4", "(3, 1, 1)"), raw(std::vector<float>(2, 0.5f)));
  put(8, dict("<f4", "(1, 1, 3)"), raw(std::vector<float>{0.5f, -0.5f, 1.0f}));
  host::NpySegmenter probs(dir, three_classes(), false);
  const auto f = [&](int i) { return (dir / (std::to_string(i) + ".npy")).string(); };
  expect_source_error(probs, 0, f(0), "shape (2, 4) is not CxHxW or HxWxC (3 classes)");
  expect_source_error(probs, 1, f(1), "shape (3, 2, 3) is ambiguous");
  expect_source_error(probs, 2, f(2), "no class axis of 3 entries");
  expect_source_error(probs, 2, f(2), "class count does not match");
  expect_source_error(probs, 3, f(3), "dtype <i8 is not supported");
  expect_source_error(probs, 4, f(4), "is not CxHxW or HxWxC");
  expect_source_error(probs, 5, f(5), "value nan at pixel (0, 0) is not a probability");
  expect_source_error(probs, 6, f(6), "not a NumPy .npy file");
  expect_source_error(probs, 7, f(7), "truncated");
  expect_source_error(probs, 8, f(8), "value -0.500000 at pixel (0, 0)");
  put(9, dict("<f4", "(1, 1, 3)"), raw(std::vector<float>{1.0f, INFINITY, 0.0f}));
  host::NpySegmenter logits(dir, three_classes(), true);
  expect_source_error(logits, 9, f(9), "logit inf at pixel (0, 0)");
  EXPECT_THROW(host::NpySegmenter(dir / "absent", three_classes(), false), ScanError);
  EXPECT_THROW(host::NpySegmenter(dir / "0.npy", three_classes(), false), ScanError);
}

TEST(PngSource, ArgmaxIdsBecomeOneHot) {
  const fs::path dir = fresh_dir("png");
  cv::Mat ids16(2, 3, CV_16UC1);
  const uint16_t v16[6] = {1, 5, 6, 0, 22, 1000};  // wall chair sofa | none, ceiling, unknown: no information
  std::memcpy(ids16.data, v16, sizeof v16);
  cv::imwrite((dir / "0.png").string(), ids16);
  cv::Mat ids8(1, 2, CV_8UC1);
  ids8.at<uint8_t>(0, 0) = 6;
  ids8.at<uint8_t>(0, 1) = 1;
  cv::imwrite((dir / "1.png").string(), ids8);
  cv::imwrite((dir / "2.png").string(), cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3)));
  host::LabelPngSegmenter source(dir, three_classes());
  const ClassConfidences a = source.segment(frame_numbered(0), 0);
  ASSERT_EQ(a.width, 3u);
  ASSERT_EQ(a.height, 2u);
  const std::vector<float> expected = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(a.values, expected);
  const ClassConfidences b = source.segment(frame_numbered(1), 1);
  EXPECT_EQ(b.values, (std::vector<float>{0, 0, 1, 1, 0, 0}));
  expect_source_error(source, 2, (dir / "2.png").string(), "expected a one-channel 8- or 16-bit label image, found 3");
  std::ofstream(dir / "3.png") << "not a png";
  expect_source_error(source, 3, (dir / "3.png").string(), "not a readable PNG");
}

// A segmentation PNG past the scan's annotation pixel budget is refused
// from its header, naming the file and its size; one within it is read.
TEST(PngSource, ImagesPastThePixelBudgetAreRefused) {
  const fs::path dir = fresh_dir("png-budget");
  cv::imwrite((dir / "0.png").string(), cv::Mat(2, 3, CV_16UC1, cv::Scalar(1)));
  cv::imwrite((dir / "1.png").string(), cv::Mat(2, 2, CV_16UC1, cv::Scalar(1)));
  host::LabelPngSegmenter source(dir, three_classes(), host::PixelBudget(4, "a test's budget"));
  expect_source_error(source, 0, (dir / "0.png").string(),
                      "3x2 pixels, over the annotation pixel budget of 4 (a test's budget)");
  EXPECT_EQ(source.segment(frame_numbered(1), 1).pixel_count(), 4u);
}

// --- ground-truth labels -------------------------------------------------

host::ScanNetLabelMap test_label_map() {
  std::vector<host::LabelMapEntry> entries;
  auto add = [&](uint32_t id, const char* raw, uint16_t nyu40) {
    host::LabelMapEntry e;
    e.id = id;
    e.raw_category = raw;
    e.category = raw;
    e.nyu40id = nyu40;
    entries.push_back(e);
  };
  add(1, "wall", 1);
  add(2, "office chair", 5);
  add(3, "couch", 6);
  add(4, "ceiling", 22);
  add(5, "chair", 5);
  add(6, "mystery", 0);
  return host::ScanNetLabelMap(entries);
}

TEST(GroundTruthLabels, OneHotThroughTheLabelMap) {
  host::GroundTruthSegmenter source(test_label_map(), three_classes());
  Frame f = frame_numbered(12);
  f.label_width = 4;
  f.label_height = 2;
  f.labels = {1, 2, 3, 4, 5, 6, 0, 1};  // ceiling (22) is outside the set, 6 maps to nyu40 0
  const ClassConfidences c = source.segment(f, 3);
  ASSERT_EQ(c.width, 4u);
  ASSERT_EQ(c.height, 2u);
  const std::vector<float> expected = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0};
  EXPECT_EQ(c.values, expected);

  f.labels[5] = 77;  // not in the map
  try {
    source.segment(f, 3);
    ADD_FAILURE() << "unknown label id accepted";
  } catch (const ScanError& e) {
    EXPECT_STREQ(e.what(), "label-filt/12.png (frame 12): label id 77 is not in the scan's label map");
  }
  // A frame without a label image has no information.
  const ClassConfidences none = source.segment(frame_numbered(13), 4);
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(none.classes, 3u);
}

// --- confidences at depth resolution -------------------------------------

TEST(DepthMapping, NearestSampleAcrossSizes) {
  // ScanNet: 1296x968 colour to 640x480 depth.
  const std::vector<uint32_t> cols = host::nearest_samples(640, 1296);
  EXPECT_EQ(cols.front(), 1u);  // centre 0.5 * 2.025 = 1.01
  EXPECT_EQ(cols[320], 649u);   // 320.5 * 2.025 = 649.01
  EXPECT_EQ(cols.back(), 1294u);  // 639.5 * 2.025 = 1294.99
  EXPECT_EQ(host::nearest_samples(4, 2), (std::vector<uint32_t>{0, 0, 1, 1}));
  EXPECT_EQ(host::nearest_samples(2, 4), (std::vector<uint32_t>{1, 3}));
  EXPECT_EQ(host::nearest_samples(3, 3), (std::vector<uint32_t>{0, 1, 2}));

  // 4x2 confidences of 2 classes to a 2x1 and an 8x4 depth image.
  ClassConfidences c = ClassConfidences::zeros(4, 2, 2);
  for (uint32_t v = 0; v < 2; ++v)
    for (uint32_t u = 0; u < 4; ++u) {
      c.pixel(u, v)[0] = static_cast<float>(v * 4 + u);
      c.pixel(u, v)[1] = 100.0f;
    }
  const ClassConfidences small = host::confidences_at_depth(c, 2, 1);
  EXPECT_EQ(small.values, (std::vector<float>{5, 100, 7, 100}));
  const ClassConfidences big = host::confidences_at_depth(c, 8, 4);
  ASSERT_EQ(big.values.size(), 8u * 4 * 2);
  for (uint32_t v = 0; v < 4; ++v)
    for (uint32_t u = 0; u < 8; ++u) EXPECT_EQ(big.pixel(u, v)[0], static_cast<float>((v / 2) * 4 + u / 2)) << u << "," << v;
  EXPECT_EQ(host::confidences_at_depth(c, 4, 2).values, c.values);
  const ClassConfidences none = host::confidences_at_depth(ClassConfidences{0, 0, 2, {}}, 3, 2);
  EXPECT_EQ(none.values, std::vector<float>(12, 0.0f));
}

// --- the simulated segmenter ---------------------------------------------

// A 640x480 frame: a wall (label 1) 4 m away with a chair (label 2,
// instance 2) 1.5 m away in a box in the middle.
Frame wall_and_chair(uint32_t index, int box_u0 = 280, int box_u1 = 360, int box_v0 = 200, int box_v1 = 280) {
  Frame f = frame_numbered(index);
  f.width = f.label_width = 640;
  f.height = f.label_height = 480;
  f.depth.assign(640 * 480, 4000);
  f.labels.assign(640 * 480, 1);
  f.instances.assign(640 * 480, 1);
  for (int v = box_v0; v < box_v1; ++v)
    for (int u = box_u0; u < box_u1; ++u) {
      f.depth[v * 640 + u] = 1500;
      f.labels[v * 640 + u] = 2;
      f.instances[v * 640 + u] = 2;
    }
  return f;
}

host::SimulatedSegmenterOptions no_errors() {
  host::SimulatedSegmenterOptions o;
  o.object_error_scale = 0;
  o.bleed_pixels = 0;
  o.near_error = o.mid_error = o.far_error = 0;
  o.blobs_per_frame = 0;
  return o;
}

std::vector<uint32_t> argmax_image(const ClassConfidences& c) {
  std::vector<uint32_t> out(c.pixel_count());
  for (size_t p = 0; p < out.size(); ++p) out[p] = host::argmax_class(c, p).value_or(99);
  return out;
}

TEST(Simulated, WithoutErrorsItIsSoftGroundTruth) {
  host::SimulatedSegmenter sim(test_label_map(), three_classes(), no_errors());
  const Frame f = wall_and_chair(0);
  const ClassConfidences c = sim.segment(f, 0);
  ASSERT_EQ(c.width, 640u);
  const std::vector<uint32_t> labels = argmax_image(c);
  size_t soft = 0;
  for (size_t p = 0; p < labels.size(); ++p) {
    ASSERT_EQ(labels[p], f.labels[p] == 1 ? 0u : 1u) << p;
    const float* v = c.values.data() + p * 3;
    EXPECT_NEAR(v[0] + v[1] + v[2], 1.0f, 1e-5f);
    soft += v[labels[p]] < 0.99f && v[labels[p]] >= 0.55f;
  }
  EXPECT_EQ(soft, labels.size());  // peaked, never one-hot
  const auto stats = sim.stats();
  ASSERT_TRUE(stats);
  EXPECT_EQ(stats->frames, 1u);
  EXPECT_DOUBLE_EQ(stats->mean_iou, 1.0);
  EXPECT_FALSE(stats->classes[2].iou.has_value());  // no sofa seen or predicted
}

TEST(Simulated, DeterministicPerSeedAndFrame) {
  host::SimulatedSegmenterOptions o;
  o.seed = 3;
  host::SimulatedSegmenter a(test_label_map(), three_classes(), o), b(test_label_map(), three_classes(), o);
  o.seed = 4;
  host::SimulatedSegmenter c(test_label_map(), three_classes(), o);
  // b sees other frames first: a frame's output does not depend on history.
  b.segment(wall_and_chair(9), 9);
  b.segment(wall_and_chair(2), 2);
  for (uint32_t i : {5u, 6u, 40u}) {
    const Frame f = wall_and_chair(i);
    const ClassConfidences ca = a.segment(f, i), cb = b.segment(f, 0), cc = c.segment(f, i);
    EXPECT_EQ(ca.values, cb.values) << "frame " << i;
    EXPECT_NE(ca.values, cc.values) << "frame " << i;
  }
  // And frames differ from one another.
  EXPECT_NE(a.segment(wall_and_chair(7), 7).values, a.segment(wall_and_chair(8), 8).values);
}

TEST(Simulated, LabelsBleedAFewPixelsOntoTheFartherSurface) {
  host::SimulatedSegmenterOptions o = no_errors();
  o.bleed_pixels = 3;
  o.bleed_share = 1.0;
  host::SimulatedSegmenter sim(test_label_map(), three_classes(), o);
  const std::vector<uint32_t> labels = argmax_image(sim.segment(wall_and_chair(0), 0));
  // The chair (x 280..359, y 200..279) grows by exactly 3 pixels (a square
  // window) onto the wall; the wall never grows onto the chair.
  for (int v = 190; v < 290; ++v)
    for (int u = 270; u < 370; ++u) {
      const bool chair = u >= 277 && u < 363 && v >= 197 && v < 283;
      ASSERT_EQ(labels[v * 640 + u], chair ? 1u : 0u) << u << "," << v;
    }
}

TEST(Simulated, ErrorRateGrowsTowardsNearAndFar) {
  host::SimulatedSegmenterOptions o;  // defaults, less what does not depend on depth
  o.object_error_scale = 0;
  o.blobs_per_frame = 0;
  o.bleed_pixels = 0;
  host::SimulatedSegmenter sim(test_label_map(), three_classes(), o);
  EXPECT_GT(sim.error_rate(0.3), 2 * sim.error_rate(2.0));
  EXPECT_GT(sim.error_rate(6.0), 2 * sim.error_rate(2.0));
  EXPECT_LT(sim.error_rate(0.6), sim.error_rate(0.4));
  EXPECT_LT(sim.error_rate(4.0), sim.error_rate(5.0));
  // A wall whose depth runs from 0.2 m (left) to 6.2 m (right): measured
  // errors by depth band follow error_rate().
  constexpr int kBands = 6;
  std::vector<double> wrong(kBands, 0), total(kBands, 0), peak(kBands, 0);
  for (uint32_t i = 0; i < 15; ++i) {
    Frame f = wall_and_chair(i, 0, 0, 0, 0);
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) f.depth[v * 640 + u] = static_cast<uint16_t>(200 + u * 6000 / 640);
    const ClassConfidences c = sim.segment(f, i);
    const std::vector<uint32_t> labels = argmax_image(c);
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) {
        const int band = std::min(kBands - 1, static_cast<int>(f.depth[v * 640 + u] * 1e-3));
        total[band] += 1;
        wrong[band] += labels[v * 640 + u] != 0;
        peak[band] += c.values[(v * 640 + u) * 3 + labels[v * 640 + u]];
      }
  }
  std::vector<double> rate(kBands);
  for (int b = 0; b < kBands; ++b) {
    rate[b] = wrong[b] / total[b];
    double expected = 0;  // error_rate() averaged over the band's depths
    for (int k = 0; k < 100; ++k) expected += sim.error_rate(std::max(0.2, b + (k + 0.5) / 100.0)) / 100.0;
    EXPECT_NEAR(rate[b], expected, 0.05) << "band " << b << " m";
  }
  EXPECT_GT(rate[0], rate[1]);
  EXPECT_GT(rate[0], 2 * rate[2]);
  EXPECT_GT(rate[5], 2 * rate[2]);
  EXPECT_GT(rate[5], rate[3]);
  // And the outputs are less sure there.
  EXPECT_LT(peak[0] / total[0], peak[2] / total[2] - 0.1);
  EXPECT_LT(peak[5] / total[5], peak[2] / total[2] - 0.1);
}

TEST(Simulated, ObjectVerdictsHoldForAFewFrames) {
  const fs::path dir = fresh_dir("hold");
  std::ofstream(dir / "m.txt") << "5 5 1\n5 6 1\n";  // a chair is half the time taken for a sofa
  host::SimulatedSegmenterOptions o = no_errors();
  o.object_error_scale = 1;
  o.confusion_file = dir / "m.txt";
  o.object_hold_frames = 10;
  host::SimulatedSegmenter sim(test_label_map(), three_classes(), o);
  int changes = 0, mistaken_frames = 0;
  bool before = false;
  for (uint32_t i = 0; i < 100; ++i) {
    Frame f = frame_numbered(i);  // 80x60: a wall 4 m away, a chair 1.5 m away in the middle
    f.width = f.label_width = 80;
    f.height = f.label_height = 60;
    f.depth.assign(80 * 60, 4000);
    f.labels.assign(80 * 60, 1);
    f.instances.assign(80 * 60, 1);
    for (int v = 20; v < 40; ++v)
      for (int u = 30; u < 50; ++u) {
        f.depth[v * 80 + u] = 1500;
        f.labels[v * 80 + u] = 2;
        f.instances[v * 80 + u] = 2;
      }
    const std::vector<uint32_t> labels = argmax_image(sim.segment(f, i));
    const bool mistaken = std::count(labels.begin(), labels.end(), 2u) > 0;
    mistaken_frames += mistaken;
    if (i > 0) changes += mistaken != before;
    before = mistaken;
  }
  // Verdicts change only where a hold window ends (10 windows in 100
  // frames, the chair's own phase adding one), and both verdicts occur.
  EXPECT_LE(changes, 10);
  EXPECT_GE(changes, 1);
  EXPECT_GT(mistaken_frames, 10);
  EXPECT_LT(mistaken_frames, 90);
}

TEST(Simulated, ConfusionsComeFromTheMatrix) {
  const fs::path dir = fresh_dir("confusion");
  std::ofstream(dir / "m.txt") << "# chair is always taken for a sofa\n5 6 1\n\n1 1 9 # wall: right 90%\n1 5 1\n";
  const ClassSet classes = three_classes();
  const host::ConfusionMatrix m = host::ConfusionMatrix::from_file(dir / "m.txt", classes);
  EXPECT_DOUBLE_EQ(m.probability(0, 0), 0.9);
  EXPECT_DOUBLE_EQ(m.probability(0, 1), 0.1);
  EXPECT_DOUBLE_EQ(m.probability(1, 2), 1.0);
  EXPECT_DOUBLE_EQ(m.probability(2, 2), 1.0);  // no sofa row: always right
  EXPECT_EQ(m.draw_mistake(0, 0.99), 1u);
  EXPECT_EQ(m.draw_mistake(2, 0.2), 0u);  // all diagonal: mistakes spread evenly
  EXPECT_EQ(m.draw_mistake(2, 0.7), 1u);

  host::SimulatedSegmenterOptions o = no_errors();
  o.object_error_scale = 1;
  o.confusion_file = dir / "m.txt";
  host::SimulatedSegmenter sim(test_label_map(), classes, o);
  const std::vector<uint32_t> labels = argmax_image(sim.segment(wall_and_chair(0), 0));
  size_t sofa = 0;
  for (size_t p = 0; p < labels.size(); ++p) sofa += labels[p] == 2;
  EXPECT_GT(sofa, 80u * 80 * 3 / 10);  // a mistaken object is relabelled over 30% .. 100% of it
  const auto stats = sim.stats();
  EXPECT_EQ(stats->classes[1].true_positives, 0u);  // the chair is never right

  // The built-in matrix: rows sum to one, the named look-alikes dominate.
  const host::ConfusionMatrix built_in = host::ConfusionMatrix::built_in(ClassSet::scannet20());
  const ClassSet s20 = ClassSet::scannet20();
  for (size_t t = 0; t < 20; ++t) {
    double sum = 0;
    for (size_t c = 0; c < 20; ++c) sum += built_in.probability(t, c);
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
  const size_t chair = *s20.index_of(5), sofa_i = *s20.index_of(6), toilet = *s20.index_of(33);
  EXPECT_GT(built_in.mistake_probability(chair, sofa_i), 5 * built_in.mistake_probability(chair, toilet));
  const size_t table = *s20.index_of(7), desk = *s20.index_of(14);
  EXPECT_GT(built_in.mistake_probability(table, desk), 0.3);
}

TEST(Simulated, BadConfusionFilesAreOneClearError) {
  const fs::path dir = fresh_dir("confusion-bad");
  const ClassSet classes = three_classes();
  auto expect_error = [&](const std::string& text, const std::string& fragment) {
    const fs::path p = dir / "m.txt";
    std::ofstream(p) << text;
    try {
      host::ConfusionMatrix::from_file(p, classes);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ScanError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string() + fragment), std::string::npos) << e.what();
    }
  };
  expect_error("1 5\n", ":1: expected 'true_id predicted_id weight'");
  expect_error("1 1 1\nchair sofa 1\n", ":2: expected");
  expect_error("1 5 1 7\n", ":1: expected");
  expect_error("1 33 1\n", ":1: class id 33 is not in the class set test3");
  expect_error("1 5 -1\n", ":1: weight -1");
  expect_error("1 5 0\n", ": the row of class 1 (wall) has no weight");
  EXPECT_THROW(host::ConfusionMatrix::from_file(dir / "absent.txt", classes), ScanError);
}

TEST(Simulated, OptionsAreChecked) {
  auto bad = [](auto change) {
    host::SimulatedSegmenterOptions o;
    change(o);
    EXPECT_THROW(host::SimulatedSegmenter(test_label_map(), three_classes(), o), std::invalid_argument);
  };
  bad([](auto& o) { o.peak_min = 0.5; });
  bad([](auto& o) { o.near_error = 1.5; });
  bad([](auto& o) { o.near_depth = 4.0; });
  bad([](auto& o) { o.object_hold_frames = 0; });
  bad([](auto& o) { o.bleed_share = -0.1; });
}

// A tiny synthetic ScanNet scan (rendered on the test's GPU), once per binary:
// every 75th frame of a 1,500-frame walk, so it sees the whole room.
class SyntheticScan : public GpuTest {
 protected:
  static const fs::path& scene() {
    static const fs::path dir = [] {
      const fs::path out = fresh_dir("synth");
      host::synth::SynthOptions o;
      o.out_dir = out;
      o.frames = 20;
      o.frame_step = 75;  // 20 views spread over a ScanNet-length walk through the room
      o.width = 160;
      o.height = 120;
      o.seed = 3;
      return host::synth::write_synthetic_scan(gpu(), o).scene_dir;
    }();
    return dir;
  }
};

TEST_F(SyntheticScan, SimulatedMiouIsThatOfARealNetwork) {
  const auto scan = host::open_scan(scene());
  const auto map = host::find_scannet_label_map(scene());
  ASSERT_TRUE(map);
  for (uint64_t seed : {1u, 2u}) {
    auto sim = host::make_segmenter("simulated-independent:" + std::to_string(seed), scan->info(), ClassSet::scannet20(), &*map);
    for (size_t i = 0; i < scan->info().frame_count; ++i) sim->segment(scan->read_frame(i), i);
    const host::SegmentationStats s = *sim->stats();
    EXPECT_EQ(s.frames, 20u);
    EXPECT_GT(s.pixels, 20u * 160 * 100);
    // Tuned to 45-60% on larger scans (docs/segmenters.md); a 20-frame scan
    // has fewer object verdicts to average, so a wider band.
    EXPECT_GT(s.mean_iou, 0.40) << "seed " << seed;
    EXPECT_LT(s.mean_iou, 0.65) << "seed " << seed;
    EXPECT_LT(s.pixel_accuracy(), 0.9);
  }
  // `labels` scores 100% on the same frames.
  host::GroundTruthSegmenter truth(*map, ClassSet::scannet20());
  host::SegmentationScore score(ClassSet::scannet20());
  const Frame f = scan->read_frame(4);
  score.add(truth.segment(f, 4), host::LabelClassTable::from_scannet_ids(*map, ClassSet::scannet20()).classes_of(f.labels, "f"),
            f.label_width, f.label_height);
  EXPECT_DOUBLE_EQ(score.stats().mean_iou, 1.0);
}

// A reconstruction decodes only the annotations its segmenter says it
// reads: each source gives the same confidences on frames read that way as
// on frames read whole.
TEST_F(SyntheticScan, SegmentersDeclareTheAnnotationsTheyRead) {
  const auto scan = host::open_scan(scene());
  const auto map = host::find_scannet_label_map(scene());
  ASSERT_TRUE(map);
  const ClassSet classes = ClassSet::scannet20();
  for (const std::string spec : {"simulated:5", "simulated-independent:5", "labels"}) {
    const auto declared = host::make_segmenter(spec, scan->info(), classes, &*map)->annotations_read();
    EXPECT_TRUE(declared.labels) << spec;
    for (size_t position : {size_t(0), size_t(3)}) {
      scan->set_read_annotations(true, true);
      const host::Frame whole = scan->read_frame(position);
      scan->set_read_annotations(declared.labels, declared.instances);
      const host::Frame trimmed = scan->read_frame(position);
      scan->set_read_annotations(true, true);
      const auto a = host::make_segmenter(spec, scan->info(), classes, &*map)->segment(whole, position);
      const auto b = host::make_segmenter(spec, scan->info(), classes, &*map)->segment(trimmed, position);
      EXPECT_EQ(a.values, b.values) << spec << " at position " << position;
    }
  }
  const fs::path dir = fresh_dir("annotations");
  for (const std::string spec : {"npy:", "npy-logits:", "png:"}) {
    const auto declared = host::make_segmenter(spec + dir.string(), scan->info(), classes, nullptr)->annotations_read();
    EXPECT_FALSE(declared.labels || declared.instances) << spec;
  }
}

// What the memory budget counts a source's confidences at: sources made
// from annotation images their pixel budget, a network's the colour image.
TEST_F(SyntheticScan, SegmentersSayHowLargeTheirOutputIs) {
  const auto scan = host::open_scan(scene());
  const auto map = host::find_scannet_label_map(scene());
  ASSERT_TRUE(map);
  const host::ScanInfo& info = scan->info();
  const uint64_t annotation = host::PixelBudget::for_annotations(info).pixels();
  EXPECT_EQ(annotation, 4 * uint64_t(std::max(info.color_width * info.color_height, info.depth_width * info.depth_height)));
  const fs::path dir = fresh_dir("output-pixels");
  const ClassSet classes = ClassSet::scannet20();
  // Made from annotation images, taken at the depth pixels where finer
  // (host/segmenters/annotations_at_depth.h).
  const uint64_t depth = uint64_t(info.depth_width) * info.depth_height;
  for (const std::string spec : {"simulated", "simulated-independent", "labels"}) {
    EXPECT_EQ(host::make_segmenter(spec, info, classes, &*map)->output_pixels(info), depth) << spec;
  }
  EXPECT_EQ(host::make_segmenter("png:" + dir.string(), info, classes, nullptr)->output_pixels(info), annotation);
  EXPECT_EQ(host::make_segmenter("npy:" + dir.string(), info, classes, nullptr)->output_pixels(info),
            uint64_t(std::max(info.color_width * info.color_height, info.depth_width * info.depth_height)));
}

TEST_F(SyntheticScan, FactoryMakesEverySource) {
  const auto scan = host::open_scan(scene());
  const auto map = host::find_scannet_label_map(scene());
  ASSERT_TRUE(map);
  const ClassSet classes = ClassSet::scannet20();
  const host::ScanInfo& info = scan->info();
  EXPECT_EQ(host::make_segmenter("simulated", info, classes, &*map)->describe(),
            "simulated network (seed 1, rdfnet_lite's confusions)");
  EXPECT_EQ(host::make_segmenter("simulated:17", info, classes, &*map)->describe(),
            "simulated network (seed 17, rdfnet_lite's confusions)");
  EXPECT_EQ(host::make_segmenter("simulated-independent", info, classes, &*map)->describe(),
            "simulated-independent (seed 1, built-in confusions)");
  EXPECT_EQ(host::make_segmenter("simulated-independent:17", info, classes, &*map)->describe(),
            "simulated-independent (seed 17, built-in confusions)");
  EXPECT_EQ(host::make_segmenter("labels", info, classes, &*map)->describe(), "labels (2D ground truth, one-hot)");
  const fs::path dir = fresh_dir("factory");
  EXPECT_EQ(host::make_segmenter("npy:" + dir.string(), info, classes, nullptr)->describe(), "npy:" + dir.string());
  EXPECT_EQ(host::make_segmenter("npy-logits:" + dir.string(), info, classes, nullptr)->describe(),
            "npy-logits:" + dir.string());
  EXPECT_EQ(host::make_segmenter("png:" + dir.string(), info, classes, nullptr)->describe(), "png:" + dir.string());

  auto expect_invalid = [&](const std::string& spec, const std::string& fragment) {
    try {
      host::make_segmenter(spec, info, classes, &*map);
      ADD_FAILURE() << spec << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_invalid("network", "unknown source 'network'; expected npy:DIR");
  expect_invalid("simulated:x", "the seed 'x' is not a non-negative integer");
  expect_invalid("simulated:", "the seed ''");
  expect_invalid("simulated:3:", "no confusion file");
  expect_invalid("simulated-independent:y", "the seed 'y' is not a non-negative integer (simulated-independent");
  expect_invalid("npy:", "no folder");
  EXPECT_THROW(host::make_segmenter("npy:" + (dir / "absent").string(), info, classes, nullptr), ScanError);
  EXPECT_THROW(host::make_segmenter("simulated:3:" + (dir / "absent.txt").string(), info, classes, &*map), ScanError);
  try {
    host::make_segmenter("labels", info, classes, nullptr);
    ADD_FAILURE() << "labels without a label map";
  } catch (const ScanError& e) {
    EXPECT_NE(std::string(e.what()).find("needs the scan's label map"), std::string::npos) << e.what();
  }
  host::ScanInfo unlabelled = info;
  unlabelled.has_labels = false;
  EXPECT_THROW(host::make_segmenter("simulated", unlabelled, classes, &*map), ScanError);
  EXPECT_THROW(host::make_segmenter("simulated-independent", unlabelled, classes, &*map), ScanError);
  EXPECT_FALSE(host::find_scannet_label_map(dir));
}

// --- the prefetcher ------------------------------------------------------

// Tags each frame's confidences with its number; fails on `fail_at`;
// counts its calls; takes a little time so the worker really runs beside
// the caller.
class TaggingSegmenter : public host::Segmenter {
 public:
  explicit TaggingSegmenter(int fail_at = -1) : fail_at_(fail_at) {}
  std::string describe() const override { return "tagger"; }
  ClassConfidences segment(const Frame& frame, size_t position) override {
    ++calls;
    std::this_thread::sleep_for(std::chrono::milliseconds(frame.index % 3));
    if (static_cast<int>(frame.index) == fail_at_) throw ScanError("/some/file.npy: broken");
    ClassConfidences c = ClassConfidences::zeros(1, 1, 2);
    c.values = {static_cast<float>(frame.index), static_cast<float>(position)};
    return c;
  }
  std::atomic<int> calls{0};

 private:
  int fail_at_;
};

host::SegmenterPrefetcher::FrameSupplier numbered_frames(int count, int fail_at = -1) {
  return [count, fail_at, k = 0]() mutable -> std::optional<host::PositionedFrame> {
    if (k >= count) return std::nullopt;
    if (k == fail_at) throw ScanError("scan.sens: frame " + std::to_string(k) + ": corrupt");
    const int i = k++;
    return host::PositionedFrame{frame_numbered(static_cast<uint32_t>(100 + i)), static_cast<size_t>(i)};
  };
}

TEST(Prefetcher, KeepsOrderAndReportsTimes) {
  for (size_t depth : {0u, 1u, 3u}) {
    TaggingSegmenter tagger;
    host::SegmenterPrefetcher prefetcher(tagger, numbered_frames(25), depth);
    int expected = 0;
    double wait = -1;
    while (auto f = prefetcher.next(&wait)) {
      EXPECT_EQ(f->frame.index, 100u + expected);
      EXPECT_EQ(f->position, static_cast<size_t>(expected));
      EXPECT_EQ(f->confidences.values, (std::vector<float>{100.0f + expected, static_cast<float>(expected)}));
      EXPECT_GE(f->segment_ms, (f->frame.index % 3) * 0.9);
      EXPECT_GE(wait, 0.0);
      ++expected;
    }
    EXPECT_EQ(expected, 25) << "depth " << depth;
    EXPECT_FALSE(prefetcher.next());
    const host::SegmenterTimings t = prefetcher.timings();
    EXPECT_EQ(t.frames, 25u);
    EXPECT_GE(t.segment_ms, 8 * 1 + 8 * 2 * 0.9);
    EXPECT_EQ(tagger.calls.load(), 25);
  }
}

TEST(Prefetcher, RunsExactlyOneFrameAhead) {
  TaggingSegmenter tagger;
  host::SegmenterPrefetcher prefetcher(tagger, numbered_frames(10), 1);
  ASSERT_TRUE(prefetcher.next());
  // While the caller works on frame 0, frame 1 is segmented, and no more.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (tagger.calls.load() < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  EXPECT_EQ(tagger.calls.load(), 2);
  double wait = -1;
  const auto f = prefetcher.next(&wait);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->frame.index, 101u);
  EXPECT_LT(wait, 20.0);  // it was ready
}

TEST(Prefetcher, ErrorsReachTheCallerAtTheirFrame) {
  for (size_t depth : {0u, 2u}) {
    TaggingSegmenter tagger(105);
    host::SegmenterPrefetcher prefetcher(tagger, numbered_frames(10), depth);
    for (uint32_t i = 0; i < 5; ++i) {
      const auto f = prefetcher.next();
      ASSERT_TRUE(f);
      EXPECT_EQ(f->frame.index, 100 + i);
    }
    try {
      prefetcher.next();
      ADD_FAILURE() << "no error";
    } catch (const ScanError& e) {
      EXPECT_STREQ(e.what(), "tagger, frame 105 (position 5): /some/file.npy: broken");
    }
    EXPECT_FALSE(prefetcher.next());
    EXPECT_EQ(tagger.calls.load(), 6);  // nothing after the failed frame
  }
  // The frame supplier's own error passes through unchanged.
  TaggingSegmenter tagger;
  host::SegmenterPrefetcher prefetcher(tagger, numbered_frames(10, 3), 1);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(prefetcher.next());
  try {
    prefetcher.next();
    ADD_FAILURE() << "no error";
  } catch (const ScanError& e) {
    EXPECT_STREQ(e.what(), "scan.sens: frame 3: corrupt");
  }
}

TEST(Prefetcher, AbandonedEarlyStopsCleanly) {
  TaggingSegmenter tagger;
  {
    host::SegmenterPrefetcher prefetcher(tagger, numbered_frames(1000), 2);
    ASSERT_TRUE(prefetcher.next());
  }
  EXPECT_LE(tagger.calls.load(), 4);
}

TEST_F(SyntheticScan, PrefetcherOverAFramePrefetcher) {
  const auto scan = host::open_scan(scene());
  const auto map = host::find_scannet_label_map(scene());
  const std::vector<size_t> positions = host::FrameSelection::parse("3:15:4").positions(scan->info().frame_count);
  host::FramePrefetcher frames(*scan, positions, 2, 2);
  host::GroundTruthSegmenter truth(*map, ClassSet::scannet20());
  host::SegmenterPrefetcher prefetcher(truth, frames, positions, 1);
  std::vector<size_t> seen;
  while (auto f = prefetcher.next()) {
    seen.push_back(f->position);
    EXPECT_EQ(f->frame.index, f->position);
    EXPECT_EQ(f->confidences.width, f->frame.label_width);
    const ClassConfidences at_depth = host::confidences_at_depth(f->confidences, f->frame.width, f->frame.height);
    EXPECT_EQ(at_depth.pixel_count(), f->frame.depth.size());
  }
  EXPECT_EQ(seen, (std::vector<size_t>{3, 7, 11}));
}

}  // namespace
}  // namespace semfuse::test
