// semfuse info SCAN: what semfuse finds in a scan, before any fusion: the
// layout it detected, frame count, image sizes, intrinsics, depth shift,
// compression, invalid poses and 2D labels. Reads headers, poses and the
// first frame's images only; needs no GPU.
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "host/cli/commands.h"
#include "host/scan/scan_source.h"

namespace semfuse::host {
namespace {

constexpr const char* kAbout = R"(Prints what semfuse reads in SCAN: the layout it detected, the number of
frames, colour and depth image sizes, depth (and colour) intrinsics, the
depth shift, the compression (.sens), how many frames have an invalid pose
(inf or NaN; reconstruct skips them) and whether 2D label images are there.

SCAN is a ScanNet .sens file, a ScanNet scene folder holding one, a folder
exported by ScanNet's SensReader (color/, depth/, pose/, intrinsic/, with
label-filt/ and instance-filt/ folders or zips), or a frame-NNNNNN folder.)";

// A float as the shortest decimal that reads back to it, so JSON shows
// 615.19519 rather than the double 615.1951904296875.
double shortest(float v) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof(text), v).ptr;
  return std::strtod(std::string(text, end).c_str(), nullptr);
}

nlohmann::json intrinsics_json(const engine::PinholeIntrinsics& k) {
  return {{"fx", shortest(k.fx)}, {"fy", shortest(k.fy)}, {"cx", shortest(k.cx)}, {"cy", shortest(k.cy)}};
}

std::string intrinsics_text(const engine::PinholeIntrinsics& k) {
  char text[160];
  std::snprintf(text, sizeof(text), "fx %.3f  fy %.3f  cx %.3f  cy %.3f", k.fx, k.fy, k.cx, k.cy);
  return text;
}

nlohmann::json info_json(const std::filesystem::path& path, const ScanInfo& info) {
  nlohmann::json j;
  j["scan"] = std::filesystem::absolute(path).lexically_normal().string();
  j["layout"] = info.layout;
  j["frames"] = info.frame_count;
  j["depth"] = {{"width", info.depth_width},
                {"height", info.depth_height},
                {"intrinsics", intrinsics_json(info.depth_intrinsics)},
                {"shift", shortest(info.depth_shift)},
                {"unit_m", shortest(info.depth_unit)}};
  if (!info.depth_compression.empty()) j["depth"]["compression"] = info.depth_compression;
  if (info.color_width > 0) {
    j["color"] = {{"width", info.color_width}, {"height", info.color_height}};
    if (info.color_intrinsics) j["color"]["intrinsics"] = intrinsics_json(*info.color_intrinsics);
    if (!info.color_compression.empty()) j["color"]["compression"] = info.color_compression;
  } else {
    j["color"] = nullptr;
  }
  if (!info.sensor_name.empty()) j["sensor"] = info.sensor_name;
  j["invalid_poses"] = info.invalid_pose_count;
  j["labels"] = {{"label_images", info.has_labels},
                 {"instance_images", info.has_instances},
                 {"frames", info.labelled_frame_count}};
  return j;
}

void print_text(const std::filesystem::path& path, const ScanInfo& info) {
  auto line = [](const char* key, const std::string& value) { std::printf("%-16s%s\n", key, value.c_str()); };
  auto size = [](uint32_t w, uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); };
  line("scan", std::filesystem::absolute(path).lexically_normal().string());
  line("layout", info.layout);
  line("frames", std::to_string(info.frame_count));
  line("depth", size(info.depth_width, info.depth_height) + "  " + intrinsics_text(info.depth_intrinsics));
  char shift[64];
  std::snprintf(shift, sizeof(shift), "%g (units per metre)", info.depth_shift);
  line("depth shift", shift);
  if (info.color_width > 0) {
    line("color", size(info.color_width, info.color_height) +
                      (info.color_intrinsics ? "  " + intrinsics_text(*info.color_intrinsics) : std::string()));
  } else {
    line("color", "none");
  }
  if (!info.color_compression.empty() || !info.depth_compression.empty()) {
    line("compression", "color " + info.color_compression + ", depth " + info.depth_compression);
  }
  if (!info.sensor_name.empty()) line("sensor", info.sensor_name);
  line("invalid poses", std::to_string(info.invalid_pose_count));
  std::string labels = "none";
  if (info.has_labels || info.has_instances) {
    labels = std::string(info.has_labels ? "label images" : "") +
             (info.has_labels && info.has_instances ? " + " : "") + (info.has_instances ? "instance images" : "") +
             " for " + std::to_string(info.labelled_frame_count) + " frames";
  }
  line("2D labels", labels);
}

int print_info(const std::filesystem::path& path, bool json) {
  const std::unique_ptr<ScanSource> scan = open_scan(path);
  if (json) {
    std::printf("%s\n", info_json(path, scan->info()).dump(2).c_str());
  } else {
    print_text(path, scan->info());
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

void add_info_command(CommandLine& semfuse) {
  struct Args {
    std::string scan;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App& cmd = semfuse.add_command("info", "what a scan holds: layout, frames, sizes, intrinsics, labels", kAbout,
                                      [args] { return print_info(args->scan, args->json); });
  cmd.add_option("SCAN", args->scan, "the scan to read")->required();
  cmd.add_flag("--json", args->json, "print the same as one JSON object");
}

}  // namespace semfuse::host
