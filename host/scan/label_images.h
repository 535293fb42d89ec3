#pragma once
// ScanNet's 2D annotations: per-frame label images (label-filt/N.png, 16-bit
// label ids) and instance images (instance-filt/N.png, 8-bit instance ids),
// found beside a scan either as folders or inside the zip archives ScanNet
// ships (<scene>_2d-label-filt.zip holding label-filt/N.png, and
// <scene>_2d-instance-filt.zip). Archives are read in place: the index of
// entries is built once, and each frame inflates only its own PNG.
// Frames without an image simply have none (ScanNet labels a subset).
// Each image's size is checked against a pixel budget from its PNG header
// before it is decoded (host/scan/pixel_budget.h).

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "host/scan/pixel_budget.h"
#include "host/scan/scan_source.h"
#include "host/scan/zip_archive.h"

namespace semfuse::host {

// One kind of annotation image ("label-filt" or "instance-filt") of a scan.
class LabelImageSet {
 public:
  // Looks in `dir` for the folder <kind>/, then <scene>_2d-<kind>.zip, then
  // the only *_2d-<kind>.zip there is. Returns nullptr when there is none;
  // throws ScanError when one exists but cannot be read.
  static std::unique_ptr<LabelImageSet> find(const std::filesystem::path& dir, const std::string& scene,
                                             const std::string& kind);
  ~LabelImageSet();
  LabelImageSet(const LabelImageSet&) = delete;
  LabelImageSet& operator=(const LabelImageSet&) = delete;

  const std::filesystem::path& path() const { return path_; }  // the folder or the archive
  bool is_archive() const { return archive_ != nullptr; }
  const std::string& kind() const { return kind_; }
  size_t size() const { return entries_.size(); }
  bool contains(uint32_t frame_number) const { return entries_.count(frame_number) != 0; }
  std::vector<uint32_t> frame_numbers() const;

  // Images over `budget` are refused (ScanError) before they are decoded.
  void limit_pixels(PixelBudget budget) { budget_ = std::move(budget); }

  // The image of `frame_number` widened to uint16, row-major; false when the
  // frame has none. Safe to call from several threads at once.
  bool read(uint32_t frame_number, std::vector<uint16_t>* pixels, uint32_t* width, uint32_t* height) const;

 private:
  LabelImageSet(std::filesystem::path path, std::string kind);

  std::filesystem::path path_;
  std::string kind_;
  // Frame number to the PNG: a file in the folder, or a member's name.
  std::map<uint32_t, std::string> entries_;
  std::unique_ptr<ZipArchive> archive_;
  PixelBudget budget_;
};

// Both kinds together, as a scan source uses them.
class FrameLabels {
 public:
  FrameLabels() = default;
  // Finds whatever annotation images `dir` holds for `scene`.
  FrameLabels(const std::filesystem::path& dir, const std::string& scene);

  // Fills frame.labels / instances / label_width / label_height for
  // `frame_number`, of the kinds asked for; the two images, when both are
  // read, must have one size.
  void read_into(uint32_t frame_number, Frame& frame, bool labels, bool instances) const;
  // Sets has_labels, has_instances and labelled_frame_count.
  void describe(ScanInfo& info) const;
  // Both kinds are refused past `budget` (PixelBudget::for_annotations of
  // the scan).
  void limit_pixels(const PixelBudget& budget);

 private:
  std::unique_ptr<LabelImageSet> labels_, instances_;
};

}  // namespace semfuse::host
