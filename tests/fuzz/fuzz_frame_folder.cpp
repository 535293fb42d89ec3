// The files of a frame folder (host/scan/frame_folder_source.h and
// host/scan/camera_files.h): a one-frame scan whose files are all valid
// but one. The input's first byte picks which file the rest of it becomes
// (modulo 4: the depth PNG, the colour PNG, the pose, the intrinsics), then
// the folder is opened and its frame read, as `reconstruct` would. The pose
// is also checked as a rigid transform, as calibration files are.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.h"
#include "host/scan/camera_checks.h"
#include "host/scan/camera_files.h"
#include "host/scan/frame_folder_source.h"
#include "host/scan/scan_source.h"

using namespace semfuse;
namespace fs = std::filesystem;

namespace {

const char* const kFiles[] = {"frame-000000.depth.png", "frame-000000.color.png", "frame-000000.pose.txt",
                              "intrinsics.K.txt"};

std::string png(const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) fuzz::finding("cannot encode the base frame");
  return std::string(bytes.begin(), bytes.end());
}

// The valid frame each input changes one file of: 4x3 pixels, depth 1 m.
const std::vector<std::string>& base_files() {
  static const std::vector<std::string> files = [] {
    cv::Mat depth(3, 4, CV_16UC1, cv::Scalar(1000));
    cv::Mat color(3, 4, CV_8UC3, cv::Scalar(40, 120, 200));
    return std::vector<std::string>{png(depth), png(color), "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n",
                                    "3 0 2\n0 3 1.5\n0 0 1\n"};
  }();
  return files;
}

const fs::path& scan_dir() {
  static const fs::path dir = [] {
    const fs::path d = fuzz::scratch_dir() / "scan";
    fs::create_directories(d);
    for (size_t i = 0; i < 4; ++i) fuzz::write_input("scan/" + std::string(kFiles[i]), base_files()[i]);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const fs::path& dir = scan_dir();
  const size_t which = data[0] % 4;
  const std::string name = "scan/" + std::string(kFiles[which]);
  const fs::path path = fuzz::write_input(name, data + 1, size - 1);
  fuzz::expect_clean<host::ScanError>(dir.string(), [&] {
    const host::FrameFolderSource source(dir);
    const host::ScanInfo& info = source.info();
    for (size_t i = 0; i < info.frame_count; ++i) {
      const host::Frame f = source.read_frame(i);
      if (f.depth.size() != size_t(f.width) * f.height || (!f.rgba.empty() && f.rgba.size() != f.depth.size())) {
        fuzz::finding("the frame's images do not match its size");
      }
    }
  });
  if (which == 2) {
    fuzz::expect_clean<host::ScanError>(path.string(),
                                        [&] { host::check_rigid_transform(host::read_matrix4(path), path.string()); });
  }
  fuzz::write_input(name, base_files()[which]);
  return 0;
}
