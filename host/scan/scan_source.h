#pragma once
// Scan sources: where RGB-D frames come from. A source knows its layout on
// disk and decodes one frame on request; read_frame is safe to call from
// several threads at once, so decoding can run ahead of the GPU.
//
// Every error names the file (and frame) and what is wrong.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/camera/pinhole.h"

namespace semfuse::host {

// Bad or missing input: the message names the file and what is wrong.
class ScanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Frame {
  uint32_t index = 0;  // the frame's number in the scan
  uint32_t width = 0, height = 0;
  std::vector<uint16_t> depth;   // sensor units, 0 = none
  float depth_unit = 0.001f;     // metres per unit
  std::vector<uint32_t> rgba;    // RGBA8 (R in the low byte) at depth resolution, or empty
  engine::PinholeIntrinsics intrinsics;  // of the depth image
  Eigen::Matrix4d camera_to_world = Eigen::Matrix4d::Identity();
  bool pose_valid = true;        // false where the pose holds inf or NaN or is not rigid (camera_checks.h)
  // 2-D annotations (ScanNet's label-filt / instance-filt images) at their
  // own native resolution, label_width x label_height; empty when the scan
  // (or this frame) has none.
  std::vector<uint16_t> labels;     // label ids (ScanNet ids), 0 = unannotated
  std::vector<uint16_t> instances;  // instance ids, 0 = none
  uint32_t label_width = 0, label_height = 0;
  double decode_ms = 0.0;        // time spent reading and decoding, but for registering colour:
  double registration_ms = 0.0;  // time spent registering colour to depth (color_registration.h)
};

struct ScanInfo {
  // Which layout open_scan found: "sens file", "scannet scene" (a folder
  // holding a .sens), "scannet export" or "frame folder".
  std::string layout;
  size_t frame_count = 0;
  uint32_t depth_width = 0, depth_height = 0;
  engine::PinholeIntrinsics depth_intrinsics;
  float depth_unit = 0.001f;     // metres per depth unit: 1 / depth_shift
  float depth_shift = 1000.0f;   // depth units per metre, as the scan records it
  // The color images' native size (before registration to depth); 0 when
  // the scan has no color.
  uint32_t color_width = 0, color_height = 0;
  std::optional<engine::PinholeIntrinsics> color_intrinsics;  // where the layout records them
  std::string color_compression, depth_compression;  // .sens only, e.g. "jpeg", "zlib"
  std::string sensor_name;                           // .sens only
  size_t invalid_pose_count = 0;  // frames whose pose is not usable (counted at open): inf or NaN, not rigid
  bool has_labels = false;        // label-filt images present
  bool has_instances = false;     // instance-filt images present
  size_t labelled_frame_count = 0;  // frames with a label or an instance image
};

class ScanSource {
 public:
  virtual ~ScanSource() = default;
  virtual const ScanInfo& info() const = 0;
  // Decodes frame `i` (0-based position in the scan, not its number).
  virtual Frame read_frame(size_t i) const = 0;
  // Which of the frame's 2-D annotations read_frame decodes (both by
  // default): a reconstruction uses them only where its segmenter does, and
  // a label and an instance PNG a frame cost as much to decode as the
  // frame's own depth and colour.
  void set_read_annotations(bool labels, bool instances) {
    read_labels_ = labels;
    read_instances_ = instances;
  }
  bool reads_labels() const { return read_labels_; }
  bool reads_instances() const { return read_instances_; }

 private:
  bool read_labels_ = true, read_instances_ = true;
};

// Detects the layout of `path` and opens it; throws ScanError when it is
// not a scan semfuse can read.
std::unique_ptr<ScanSource> open_scan(const std::filesystem::path& path);

// Which frames to use: START:END:STEP over positions, END exclusive, any part
// optional ("100:", ":500", "::5"); one number is one frame. Any whole
// number up to SIZE_MAX is taken (an END past the scan ends with it).
struct FrameSelection {
  size_t start = 0;
  size_t end = SIZE_MAX;
  size_t step = 1;
  std::string text;  // as parsed, for messages; empty: every frame
  // Throws std::invalid_argument naming the option and why.
  static FrameSelection parse(const std::string& text);
  // The positions selected from a scan of `frame_count` frames, in order.
  // A selection of no frames is surely a mistake: std::invalid_argument
  // naming the selection and the scan's frame count.
  std::vector<size_t> positions(size_t frame_count) const;
};

}  // namespace semfuse::host
