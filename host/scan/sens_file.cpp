#include "host/scan/sens_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <libdeflate.h>
#include <zlib.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "host/runtime/atomic_file.h"
#include "host/scan/camera_checks.h"
#include "host/scan/image_signature.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace fs = std::filesystem;

// The format is little endian and this code copies fields as they lie.
static_assert(std::endian::native == std::endian::little, "the .sens reader assumes a little-endian host");

namespace {

constexpr uint32_t kVersion = 4;
// A frame's fixed part: float32[16] pose, four uint64 (two timestamps, two byte counts).
constexpr size_t kFrameHeaderBytes = 16 * 4 + 4 * 8;
constexpr size_t kImuRecordBytes = 128;
// Past this, a header is corrupt rather than from a sensor: no sensor name
// runs to a megabyte. (Image sizes and the depth shift: camera_checks.h.)
constexpr uint64_t kMaxSensorName = uint64_t(1) << 20;

std::string size_text(uint32_t w, uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); }

Eigen::Matrix4f matrix_from_row_major(const float* v) {
  Eigen::Matrix4f m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[r * 4 + c];
  }
  return m;
}

template <typename T>
void put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

void put_matrix(std::ostream& out, const Eigen::Matrix4f& m) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) put(out, m(r, c));
  }
}

}  // namespace

std::string sens_compression_name(SensColorCompression c) {
  switch (c) {
    case SensColorCompression::unknown: return "unknown";
    case SensColorCompression::raw: return "raw";
    case SensColorCompression::png: return "png";
    case SensColorCompression::jpeg: return "jpeg";
  }
  return std::to_string(static_cast<int32_t>(c));
}

std::string sens_compression_name(SensDepthCompression c) {
  switch (c) {
    case SensDepthCompression::unknown: return "unknown";
    case SensDepthCompression::raw: return "raw";
    case SensDepthCompression::zlib: return "zlib";
    case SensDepthCompression::occi: return "occi";
  }
  return std::to_string(static_cast<int32_t>(c));
}

// ---------------------------------------------------------------- reading

SensReader::SensReader(fs::path path) : path_(std::move(path)) {
  const std::string file = path_.string();
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw ScanError(file + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw ScanError(file + ": not a regular file");
  }
  file_size_ = static_cast<uint64_t>(st.st_size);
  try {
    uint64_t pos = 0;
    auto read_header = [&](void* out, size_t bytes) {
      read_at(pos, out, bytes, "header");
      pos += bytes;
    };
    read_header(&header_.version, 4);
    if (header_.version != kVersion) {
      throw ScanError(file + ": .sens version " + std::to_string(header_.version) + ", expected version 4");
    }
    uint64_t name_bytes = 0;
    read_header(&name_bytes, 8);
    if (name_bytes > kMaxSensorName || name_bytes > file_size_) {
      throw ScanError(file + ": sensor name of " + std::to_string(name_bytes) +
                      " bytes is not plausible (truncated or corrupt header)");
    }
    header_.sensor_name.resize(name_bytes);
    read_header(header_.sensor_name.data(), name_bytes);
    float matrices[4][16];
    read_header(matrices, sizeof(matrices));
    header_.color_intrinsic = matrix_from_row_major(matrices[0]);
    header_.color_extrinsic = matrix_from_row_major(matrices[1]);
    header_.depth_intrinsic = matrix_from_row_major(matrices[2]);
    header_.depth_extrinsic = matrix_from_row_major(matrices[3]);
    int32_t compression[2];
    read_header(compression, sizeof(compression));
    header_.color_compression = static_cast<SensColorCompression>(compression[0]);
    header_.depth_compression = static_cast<SensDepthCompression>(compression[1]);
    uint32_t sizes[4];
    read_header(sizes, sizeof(sizes));
    header_.color_width = sizes[0];
    header_.color_height = sizes[1];
    header_.depth_width = sizes[2];
    header_.depth_height = sizes[3];
    read_header(&header_.depth_shift, 4);
    uint64_t frame_count = 0;
    read_header(&frame_count, 8);

    const auto cc = header_.color_compression;
    if (cc != SensColorCompression::raw && cc != SensColorCompression::png && cc != SensColorCompression::jpeg) {
      throw ScanError(file + ": colour compression " + sens_compression_name(cc) + " (" +
                      std::to_string(compression[0]) + ") is not supported (raw 0, png 1, jpeg 2 are)");
    }
    const auto dc = header_.depth_compression;
    if (dc != SensDepthCompression::raw && dc != SensDepthCompression::zlib) {
      throw ScanError(file + ": depth compression " + sens_compression_name(dc) + " (" +
                      std::to_string(compression[1]) + ") is not supported (raw 0, zlib 1 are)");
    }
    check_image_size(header_.color_width, header_.color_height, "colour", file);
    check_image_size(header_.depth_width, header_.depth_height, "depth", file);
    check_depth_shift(header_.depth_shift, file);

    // One pass over the frames: keep the fixed part, seek past the images.
    // The count is only trusted as far as the file reaches.
    frames_.reserve(std::min<uint64_t>(frame_count, (file_size_ - pos) / kFrameHeaderBytes));
    for (uint64_t i = 0; i < frame_count; ++i) {
      const std::string frame = "frame " + std::to_string(i);
      if (file_size_ - pos < kFrameHeaderBytes) {
        throw ScanError(file + ": " + frame + ": truncated in the frame table (the header says " +
                        std::to_string(frame_count) + " frames; the file ends at byte " +
                        std::to_string(file_size_) + ")");
      }
      unsigned char fixed[kFrameHeaderBytes];
      read_at(pos, fixed, sizeof(fixed), "frame table");
      SensFrameRecord rec;
      float pose[16];
      std::memcpy(pose, fixed, sizeof(pose));
      rec.camera_to_world = matrix_from_row_major(pose);
      std::memcpy(&rec.color_timestamp, fixed + 64, 8);
      std::memcpy(&rec.depth_timestamp, fixed + 72, 8);
      std::memcpy(&rec.color_bytes, fixed + 80, 8);
      std::memcpy(&rec.depth_bytes, fixed + 88, 8);
      pos += kFrameHeaderBytes;
      const uint64_t left = file_size_ - pos;
      if (rec.color_bytes > left || rec.depth_bytes > left - rec.color_bytes) {
        throw ScanError(file + ": " + frame + ": truncated payload (" + std::to_string(rec.color_bytes) +
                        " colour + " + std::to_string(rec.depth_bytes) + " depth bytes, " + std::to_string(left) +
                        " left in the file)");
      }
      rec.color_offset = pos;
      pos += rec.color_bytes + rec.depth_bytes;
      frames_.push_back(rec);
    }
    if (file_size_ - pos < 8) {
      throw ScanError(file + ": truncated after frame " + std::to_string(frame_count) +
                      " of " + std::to_string(frame_count) + " (no IMU count)");
    }
    read_at(pos, &imu_count_, 8, "IMU count");
    pos += 8;
    if (imu_count_ > (file_size_ - pos) / kImuRecordBytes) {
      throw ScanError(file + ": truncated in the IMU records (" + std::to_string(imu_count_) + " announced)");
    }
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

SensReader::~SensReader() {
  if (fd_ >= 0) ::close(fd_);
}

void SensReader::read_at(uint64_t offset, void* out, size_t bytes, const char* what) const {
  auto* dst = static_cast<char*>(out);
  size_t done = 0;
  while (done < bytes) {
    const ssize_t got = ::pread(fd_, dst + done, bytes - done, static_cast<off_t>(offset + done));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw ScanError(path_.string() + ": read error in the " + what + ": " + std::strerror(errno));
    if (got == 0) {
      throw ScanError(path_.string() + ": truncated " + what + " (file ends at byte " + std::to_string(file_size_) +
                      ")");
    }
    done += static_cast<size_t>(got);
  }
}

std::pair<uint32_t, uint32_t> reduced_color_size(uint32_t width, uint32_t height, uint32_t reduction) {
  return {(width + reduction - 1) / reduction, (height + reduction - 1) / reduction};
}

SensImages SensReader::read_frame(size_t i, uint32_t color_reduction) const {
  if (i >= frames_.size()) throw std::out_of_range("frame position out of range");
  if (color_reduction != 1 && (header_.color_compression != SensColorCompression::jpeg ||
                               (color_reduction != 2 && color_reduction != 4 && color_reduction != 8))) {
    throw std::invalid_argument("SensReader: colour is reduced by 2, 4 or 8, and only JPEG colour");
  }
  const SensFrameRecord& rec = frames_[i];
  const std::string where = path_.string() + ": frame " + std::to_string(i);
  std::vector<unsigned char> bytes(rec.color_bytes + rec.depth_bytes);
  read_at(rec.color_offset, bytes.data(), bytes.size(), "frame payload");
  const unsigned char* color = bytes.data();
  const unsigned char* depth = bytes.data() + rec.color_bytes;
  const SensHeader& h = header_;
  SensImages out;

  const auto [color_width, color_height] = reduced_color_size(h.color_width, h.color_height, color_reduction);
  out.rgb_width = color_width;
  out.rgb_height = color_height;
  const size_t color_pixels = size_t(color_width) * color_height;
  if (h.color_compression == SensColorCompression::raw) {
    if (rec.color_bytes != color_pixels * 3) {
      throw ScanError(where + ": raw colour holds " + std::to_string(rec.color_bytes) + " bytes, expected " +
                      size_text(h.color_width, h.color_height) + "x3 = " + std::to_string(color_pixels * 3));
    }
    out.rgb.assign(color, color + rec.color_bytes);
  } else {
    const ImageFormat format =
        h.color_compression == SensColorCompression::jpeg ? ImageFormat::jpeg : ImageFormat::png;
    const char* kind = image_format_name(format);
    // Only the decoder the header names: imdecode would pick any of
    // OpenCV's by the bytes (host/scan/image_signature.h).
    if (!has_image_signature(std::span<const uint8_t>(color, rec.color_bytes), format)) {
      throw ScanError(where + ": colour " + kind + " does not decode (not " + kind + " data: no " + kind +
                      " signature)");
    }
    cv::Mat bgr;
    try {
      const cv::Mat encoded(1, static_cast<int>(rec.color_bytes), CV_8UC1, const_cast<unsigned char*>(color));
      const int flags = color_reduction == 8   ? cv::IMREAD_REDUCED_COLOR_8
                        : color_reduction == 4 ? cv::IMREAD_REDUCED_COLOR_4
                        : color_reduction == 2 ? cv::IMREAD_REDUCED_COLOR_2
                                               : cv::IMREAD_COLOR;
      if (rec.color_bytes > 0) bgr = cv::imdecode(encoded, flags);
    } catch (const cv::Exception& e) {
      throw ScanError(where + ": colour " + kind + " does not decode (" + e.what() + ")");
    }
    if (bgr.empty()) throw ScanError(where + ": colour " + kind + " does not decode (corrupt image data)");
    if (uint32_t(bgr.cols) != color_width || uint32_t(bgr.rows) != color_height) {
      throw ScanError(where + ": colour " + kind + " is " + size_text(bgr.cols, bgr.rows) + ", the header says " +
                      size_text(h.color_width, h.color_height) +
                      (color_reduction > 1 ? " (" + size_text(color_width, color_height) + " reduced)" : ""));
    }
    out.rgb.resize(color_pixels * 3);
    cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, out.rgb.data());
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  }

  const size_t depth_pixels = size_t(h.depth_width) * h.depth_height;
  const size_t depth_size = depth_pixels * 2;
  out.depth.resize(depth_pixels);
  if (h.depth_compression == SensDepthCompression::raw) {
    if (rec.depth_bytes != depth_size) {
      throw ScanError(where + ": raw depth holds " + std::to_string(rec.depth_bytes) + " bytes, expected " +
                      size_text(h.depth_width, h.depth_height) + "x2 = " + std::to_string(depth_size));
    }
    std::memcpy(out.depth.data(), depth, depth_size);
  } else {
    // Straight into the depth image: libdeflate says whether the stream
    // ends short of it, would run past it, or is corrupt (its Adler-32
    // included), and inflates three times as fast as zlib here (0.6 against
    // 1.9 ms a 640x480 frame).
    const std::unique_ptr<libdeflate_decompressor, decltype(&libdeflate_free_decompressor)> inflater(
        libdeflate_alloc_decompressor(), &libdeflate_free_decompressor);
    if (!inflater) throw std::bad_alloc();
    size_t got = 0;
    const libdeflate_result rc =
        libdeflate_zlib_decompress(inflater.get(), depth, rec.depth_bytes, out.depth.data(), depth_size, &got);
    if ((rc == LIBDEFLATE_SUCCESS && got != depth_size) || rc == LIBDEFLATE_INSUFFICIENT_SPACE) {
      throw ScanError(where + ": zlib depth inflates to " +
                      (rc == LIBDEFLATE_SUCCESS ? std::to_string(got) + " bytes" : std::string("more bytes")) +
                      ", expected " + size_text(h.depth_width, h.depth_height) + "x2 = " + std::to_string(depth_size));
    }
    if (rc != LIBDEFLATE_SUCCESS) throw ScanError(where + ": corrupt zlib depth data (invalid or cut short)");
  }
  return out;
}

// ---------------------------------------------------------------- writing

SensWriter::SensWriter(fs::path path, SensHeader header, int jpeg_quality)
    : path_(std::move(path)), header_(std::move(header)), jpeg_quality_(jpeg_quality) {
  const auto cc = header_.color_compression;
  if (cc != SensColorCompression::raw && cc != SensColorCompression::png && cc != SensColorCompression::jpeg) {
    throw std::invalid_argument("SensWriter: colour compression must be raw, png or jpeg");
  }
  const auto dc = header_.depth_compression;
  if (dc != SensDepthCompression::raw && dc != SensDepthCompression::zlib) {
    throw std::invalid_argument("SensWriter: depth compression must be raw or zlib");
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) throw std::invalid_argument("SensWriter: JPEG quality outside 1..100");
  for (const auto& [w, h] : {std::pair{header_.color_width, header_.color_height},
                            std::pair{header_.depth_width, header_.depth_height}}) {
    if (w == 0 || h == 0 || uint64_t(w) * h > kMaxImagePixels) throw std::invalid_argument("SensWriter: bad image size");
  }
  if (!(header_.depth_shift > 0)) throw std::invalid_argument("SensWriter: depth shift must be positive");
  header_.version = kVersion;

  file_ = std::make_unique<AtomicFile>(path_);
  std::ostream& out = file_->stream();
  put(out, header_.version);
  put(out, uint64_t(header_.sensor_name.size()));
  out.write(header_.sensor_name.data(), static_cast<std::streamsize>(header_.sensor_name.size()));
  put_matrix(out, header_.color_intrinsic);
  put_matrix(out, header_.color_extrinsic);
  put_matrix(out, header_.depth_intrinsic);
  put_matrix(out, header_.depth_extrinsic);
  put(out, static_cast<int32_t>(header_.color_compression));
  put(out, static_cast<int32_t>(header_.depth_compression));
  put(out, header_.color_width);
  put(out, header_.color_height);
  put(out, header_.depth_width);
  put(out, header_.depth_height);
  put(out, header_.depth_shift);
  frame_count_offset_ = static_cast<uint64_t>(out.tellp());
  put(out, uint64_t(0));  // patched by finish()
  if (!out) throw std::runtime_error(path_.string() + ": write failed");
}

SensWriter::~SensWriter() = default;  // AtomicFile removes the unfinished temporary file

void SensWriter::add_frame(std::span<const uint8_t> rgb, std::span<const uint16_t> depth,
                           const Eigen::Matrix4d& camera_to_world, uint64_t color_timestamp,
                           uint64_t depth_timestamp) {
  if (finished_) throw std::logic_error("SensWriter: add_frame after finish");
  const size_t color_pixels = size_t(header_.color_width) * header_.color_height;
  const size_t depth_pixels = size_t(header_.depth_width) * header_.depth_height;
  if (rgb.size() != color_pixels * 3) throw std::invalid_argument("SensWriter: colour image of the wrong size");
  if (depth.size() != depth_pixels) throw std::invalid_argument("SensWriter: depth image of the wrong size");

  std::vector<unsigned char> color_bytes;
  if (header_.color_compression == SensColorCompression::raw) {
    color_bytes.assign(rgb.begin(), rgb.end());
  } else {
    const cv::Mat in(static_cast<int>(header_.color_height), static_cast<int>(header_.color_width), CV_8UC3,
                     const_cast<uint8_t*>(rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(in, bgr, cv::COLOR_RGB2BGR);
    const bool jpeg = header_.color_compression == SensColorCompression::jpeg;
    const std::vector<int> params =
        jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, jpeg_quality_} : std::vector<int>{};
    if (!cv::imencode(jpeg ? ".jpg" : ".png", bgr, color_bytes, params)) {
      throw std::runtime_error(path_.string() + ": colour encoding failed");
    }
  }

  std::vector<unsigned char> depth_bytes;
  const auto* depth_raw = reinterpret_cast<const unsigned char*>(depth.data());
  if (header_.depth_compression == SensDepthCompression::raw) {
    depth_bytes.assign(depth_raw, depth_raw + depth.size_bytes());
  } else {
    uLongf size = compressBound(static_cast<uLong>(depth.size_bytes()));
    depth_bytes.resize(size);
    // Fastest level: depth images gain little from more effort, and a
    // synthetic scan writes thousands of them.
    if (compress2(depth_bytes.data(), &size, depth_raw, static_cast<uLong>(depth.size_bytes()), Z_BEST_SPEED) != Z_OK) {
      throw std::runtime_error(path_.string() + ": zlib compression failed");
    }
    depth_bytes.resize(size);
  }

  std::ostream& out = file_->stream();
  put_matrix(out, camera_to_world.cast<float>());
  put(out, color_timestamp);
  put(out, depth_timestamp);
  put(out, uint64_t(color_bytes.size()));
  put(out, uint64_t(depth_bytes.size()));
  out.write(reinterpret_cast<const char*>(color_bytes.data()), static_cast<std::streamsize>(color_bytes.size()));
  out.write(reinterpret_cast<const char*>(depth_bytes.data()), static_cast<std::streamsize>(depth_bytes.size()));
  if (!out) throw std::runtime_error(path_.string() + ": write failed (disk full?)");
  ++frames_;
}

void SensWriter::finish() {
  if (finished_) return;
  std::ostream& out = file_->stream();
  put(out, uint64_t(0));  // no IMU records
  out.seekp(static_cast<std::streamoff>(frame_count_offset_));
  put(out, uint64_t(frames_));
  out.seekp(0, std::ios::end);
  if (!out) throw std::runtime_error(path_.string() + ": write failed (disk full?)");
  file_->commit();
  finished_ = true;
}

}  // namespace semfuse::host
