#include "host/scan/scan_source.h"

#include <algorithm>

#include "host/scan/frame_folder_source.h"

namespace semfuse::host {

std::unique_ptr<ScanSource> open_scan(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw ScanError(path.string() + ": no such file or folder");
  if (std::filesystem::is_directory(path, ec) && FrameFolderSource::detect(path)) {
    return std::make_unique<FrameFolderSource>(path);
  }
  throw ScanError(path.string() +
                  ": not a scan semfuse can read (expected a folder of frame-NNNNNN.depth.png, "
                  "frame-NNNNNN.color.png|jpg, frame-NNNNNN.pose.txt and intrinsics.K.txt)");
}

FrameSelection FrameSelection::parse(const std::string& text) {
  FrameSelection s;
  std::vector<std::string> parts(1);
  for (char c : text) {
    if (c == ':') {
      parts.emplace_back();
    } else {
      parts.back() += c;
    }
  }
  auto number = [&](const std::string& p) -> size_t {
    if (p.empty() || !std::all_of(p.begin(), p.end(), [](unsigned char c) { return std::isdigit(c); })) {
      throw std::invalid_argument("--frames '" + text + "': expected START:END:STEP with whole numbers");
    }
    return std::stoull(p);
  };
  if (parts.size() > 3) throw std::invalid_argument("--frames '" + text + "': expected START:END:STEP");
  if (!parts[0].empty()) s.start = number(parts[0]);
  if (parts.size() == 1 && !parts[0].empty()) s.end = s.start + 1;  // a single frame
  if (parts.size() > 1 && !parts[1].empty()) s.end = number(parts[1]);
  if (parts.size() > 2 && !parts[2].empty()) s.step = number(parts[2]);
  if (s.step == 0) throw std::invalid_argument("--frames '" + text + "': STEP must be at least 1");
  return s;
}

std::vector<size_t> FrameSelection::positions(size_t frame_count) const {
  std::vector<size_t> out;
  for (size_t i = start; i < std::min(end, frame_count); i += step) out.push_back(i);
  return out;
}

}  // namespace semfuse::host
