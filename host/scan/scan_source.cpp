#include "host/scan/scan_source.h"

#include <algorithm>
#include <charconv>
#include <stdexcept>

#include "host/scan/frame_folder_source.h"
#include "host/scan/scannet_export_source.h"
#include "host/scan/sens_source.h"

namespace semfuse::host {

namespace {

// The .sens files directly inside `dir`, sorted.
std::vector<std::filesystem::path> sens_files_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".sens" && e.is_regular_file(ec)) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

std::unique_ptr<ScanSource> open_scan(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw ScanError(path.string() + ": no such file or folder");
  if (!fs::is_directory(path, ec)) {
    // Annotation images are looked for beside the file, under its name.
    if (path.extension() == ".sens") {
      return std::make_unique<SensSource>(path, "sens file", path.parent_path().empty() ? "." : path.parent_path(),
                                          path.stem().string());
    }
    throw ScanError(path.string() + ": not a scan semfuse can read (a scan file must be a ScanNet .sens)");
  }

  // A ScanNet scene folder: <name>/<name>.sens, or exactly one *.sens.
  fs::path dir = fs::absolute(path, ec).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  const fs::path named = path / (dir.filename().string() + ".sens");
  if (fs::is_regular_file(named, ec)) {
    return std::make_unique<SensSource>(named, "scannet scene", path, dir.filename().string());
  }
  const std::vector<fs::path> sens = sens_files_in(path);
  if (sens.size() == 1) return std::make_unique<SensSource>(sens.front(), "scannet scene", path, sens.front().stem().string());
  if (sens.size() > 1) {
    throw ScanError(path.string() + ": holds " + std::to_string(sens.size()) + " .sens files (" +
                    sens[0].filename().string() + ", " + sens[1].filename().string() + ", ...) and none named " +
                    named.filename().string() + "; pass the one to read");
  }

  // An export: color/, depth/, pose/, intrinsic/ (+ label images).
  const std::vector<std::string> folders = ScanNetExportSource::present_folders(path);
  if (folders.size() == 4) return std::make_unique<ScanNetExportSource>(path);
  if (FrameFolderSource::detect(path)) return std::make_unique<FrameFolderSource>(path);

  std::string found;
  for (const std::string& f : folders) found += (found.empty() ? "" : ", ") + f + "/";
  throw ScanError(path.string() +
                  ": not a scan semfuse can read; looked for a ScanNet .sens file (" + named.filename().string() +
                  " or a single *.sens), a ScanNet export (color/, depth/, pose/ and intrinsic/" +
                  (found.empty() ? std::string() : "; found only " + found) +
                  ") and a frame folder (frame-NNNNNN.depth.png, .color.png|jpg, .pose.txt, intrinsics.K.txt)");
}

FrameSelection FrameSelection::parse(const std::string& text) {
  FrameSelection s;
  s.text = text;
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
    size_t value = 0;
    if (std::from_chars(p.data(), p.data() + p.size(), value).ec != std::errc()) {
      throw std::invalid_argument("--frames '" + text + "': " + p + " is out of range (at most " +
                                  std::to_string(SIZE_MAX) + ")");
    }
    return value;
  };
  if (parts.size() > 3) throw std::invalid_argument("--frames '" + text + "': expected START:END:STEP");
  if (!parts[0].empty()) s.start = number(parts[0]);
  // A single frame; the last position there is selects nothing.
  if (parts.size() == 1 && !parts[0].empty()) s.end = s.start == SIZE_MAX ? SIZE_MAX : s.start + 1;
  if (parts.size() > 1 && !parts[1].empty()) s.end = number(parts[1]);
  if (parts.size() > 2 && !parts[2].empty()) s.step = number(parts[2]);
  if (s.step == 0) throw std::invalid_argument("--frames '" + text + "': STEP must be at least 1");
  return s;
}

std::vector<size_t> FrameSelection::positions(size_t frame_count) const {
  std::vector<size_t> out;
  const size_t end_here = std::min(end, frame_count);
  // i + step may pass SIZE_MAX (a STEP of 18446744073709551615 wrapped
  // round and walked the scan backwards): stop before it would.
  for (size_t i = start; i < end_here; i += step) {
    out.push_back(i);
    if (step >= end_here - i) break;
  }
  if (out.empty()) {
    if (frame_count == 0) throw std::invalid_argument("the scan has no frames");
    throw std::invalid_argument("--frames '" + text + "' selects none of the scan's " + std::to_string(frame_count) +
                                " frames (positions 0 .. " + std::to_string(frame_count - 1) + ")");
  }
  return out;
}

}  // namespace semfuse::host
