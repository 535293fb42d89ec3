#pragma once
// ScanNet's .sens file, version 4 (little endian, packed; see docs/formats.md):
// a header with the sensor name, colour and depth calibration, compression
// kinds and image sizes, then frames of pose, timestamps and the compressed
// colour and depth bytes, then IMU records.
//
// SensReader indexes the frames in one pass over the file (pose, timestamps
// and where the bytes lie, seeking past the images), so opening costs a few
// hundred bytes per frame of memory, and decodes one frame on request.
// SensWriter streams frames out (the synthetic scans and the tests use it).
// Every error names the file, and the frame where there is one.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::host {

class AtomicFile;

enum class SensColorCompression : int32_t { unknown = -1, raw = 0, png = 1, jpeg = 2 };
enum class SensDepthCompression : int32_t { unknown = -1, raw = 0, zlib = 1, occi = 2 };

// "jpeg", "png", "raw", "zlib", "occi", "unknown", or the number.
std::string sens_compression_name(SensColorCompression c);
std::string sens_compression_name(SensDepthCompression c);

struct SensHeader {
  uint32_t version = 4;
  std::string sensor_name;
  // Row-major in the file. Intrinsics are 4x4 pinhole matrices; extrinsics
  // are each camera's camera-to-rig transform.
  Eigen::Matrix4f color_intrinsic = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f color_extrinsic = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f depth_intrinsic = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f depth_extrinsic = Eigen::Matrix4f::Identity();
  SensColorCompression color_compression = SensColorCompression::jpeg;
  SensDepthCompression depth_compression = SensDepthCompression::zlib;
  uint32_t color_width = 0, color_height = 0;
  uint32_t depth_width = 0, depth_height = 0;
  float depth_shift = 1000.0f;  // depth units per metre
};

// One frame's entry in the index: everything but the image bytes.
struct SensFrameRecord {
  Eigen::Matrix4f camera_to_world = Eigen::Matrix4f::Identity();  // -inf entries: tracking lost
  uint64_t color_timestamp = 0, depth_timestamp = 0;
  uint64_t color_offset = 0;  // file offset of the colour bytes; the depth bytes follow them
  uint64_t color_bytes = 0, depth_bytes = 0;
};

// A decoded frame: RGB8 (R G B bytes) at colour size (or reduced, see
// read_frame), uint16 at depth size.
struct SensImages {
  std::vector<uint8_t> rgb;
  uint32_t rgb_width = 0, rgb_height = 0;
  std::vector<uint16_t> depth;
};

// The colour image's size when read at 1 / `reduction` of each side: what
// libjpeg's DCT scaling gives, ceil(width / reduction) x ceil(height / reduction).
std::pair<uint32_t, uint32_t> reduced_color_size(uint32_t width, uint32_t height, uint32_t reduction);

class SensReader {
 public:
  // Reads and checks the header, then indexes every frame. Throws ScanError
  // for a wrong version, a truncated file, an unsupported compression or
  // sizes no sensor produces.
  explicit SensReader(std::filesystem::path path);
  ~SensReader();
  SensReader(const SensReader&) = delete;
  SensReader& operator=(const SensReader&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const SensHeader& header() const { return header_; }
  size_t frame_count() const { return frames_.size(); }
  const SensFrameRecord& frame(size_t i) const { return frames_.at(i); }
  uint64_t imu_count() const { return imu_count_; }

  // Reads frame i's bytes (pread: no shared file position, so any number of
  // threads may call this at once) and decodes them, checking every size.
  // JPEG colour may be decoded at 1 / `color_reduction` (2, 4 or 8) of
  // each side (reduced_color_size) by libjpeg's DCT scaling, which does a
  // fraction of the full decode's work; other colour compressions take 1
  // only (std::invalid_argument otherwise).
  SensImages read_frame(size_t i, uint32_t color_reduction = 1) const;

 private:
  void read_at(uint64_t offset, void* out, size_t bytes, const char* what) const;

  std::filesystem::path path_;
  int fd_ = -1;
  uint64_t file_size_ = 0;
  SensHeader header_;
  std::vector<SensFrameRecord> frames_;
  uint64_t imu_count_ = 0;
};

class SensWriter {
 public:
  // Writes the header now (frame count 0 until finish()) to a temporary
  // name beside `path`. Colour compression raw, PNG or JPEG (at
  // `jpeg_quality`, 1..100); depth raw or zlib. Throws std::invalid_argument
  // for an unsupported choice or an empty size.
  SensWriter(std::filesystem::path path, SensHeader header, int jpeg_quality = 95);
  // Without finish(), the temporary file is removed and `path` untouched.
  ~SensWriter();
  SensWriter(const SensWriter&) = delete;
  SensWriter& operator=(const SensWriter&) = delete;

  // rgb: color_width*color_height*3 bytes R G B; depth: depth_width*depth_height.
  void add_frame(std::span<const uint8_t> rgb, std::span<const uint16_t> depth, const Eigen::Matrix4d& camera_to_world,
                 uint64_t color_timestamp = 0, uint64_t depth_timestamp = 0);
  // Writes the IMU count (0), patches the frame count and moves the file
  // into place. Throws on any I/O error.
  void finish();
  size_t frames_written() const { return frames_; }

 private:
  std::filesystem::path path_;
  SensHeader header_;
  int jpeg_quality_;
  std::unique_ptr<AtomicFile> file_;
  uint64_t frame_count_offset_ = 0;
  size_t frames_ = 0;
  bool finished_ = false;
};

}  // namespace semfuse::host
