#include "host/scan/label_images.h"

#include <opencv2/imgcodecs.hpp>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>

#include "host/scan/frame_number.h"
#include "host/scan/gray_png.h"
#include "host/scan/image_signature.h"

namespace semfuse::host {
namespace fs = std::filesystem;

LabelImageSet::LabelImageSet(fs::path path, std::string kind) : path_(std::move(path)), kind_(std::move(kind)) {}
LabelImageSet::~LabelImageSet() = default;

std::unique_ptr<LabelImageSet> LabelImageSet::find(const fs::path& dir, const std::string& scene,
                                                   const std::string& kind) {
  std::error_code ec;
  const std::regex png_name(R"((\d+)\.png)");
  if (fs::is_directory(dir / kind, ec)) {
    std::unique_ptr<LabelImageSet> set(new LabelImageSet(dir / kind, kind));
    for (const auto& e : fs::directory_iterator(dir / kind, ec)) {
      std::smatch m;
      const std::string name = e.path().filename().string();
      if (!std::regex_match(name, m, png_name)) continue;
      set->entries_[frame_number_in_name(m[1].str(), e.path().string())] = e.path().string();
    }
    return set;
  }

  fs::path zip = dir / (scene + "_2d-" + kind + ".zip");
  if (!fs::exists(zip, ec)) {
    const std::string suffix = "_2d-" + kind + ".zip";
    std::vector<fs::path> candidates;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        candidates.push_back(e.path());
      }
    }
    if (candidates.size() != 1) return nullptr;  // none, or several and none named after the scene
    zip = candidates.front();
  }

  std::unique_ptr<LabelImageSet> set(new LabelImageSet(zip, kind));
  set->archive_ = std::make_unique<ZipArchive>(zip);
  // Members are <kind>/N.png, possibly under a leading folder.
  const std::regex member("(?:.*/)?" + kind + R"(/(\d+)\.png)");
  for (const std::string& name : set->archive_->names()) {
    std::smatch m;
    if (std::regex_match(name, m, member)) {
      set->entries_.emplace(frame_number_in_name(m[1].str(), zip.string() + ": " + name), name);
    }
  }
  return set;
}

std::vector<uint32_t> LabelImageSet::frame_numbers() const {
  std::vector<uint32_t> out;
  for (const auto& [number, entry] : entries_) out.push_back(number);
  return out;
}

bool LabelImageSet::read(uint32_t frame_number, std::vector<uint16_t>* pixels, uint32_t* width,
                         uint32_t* height) const {
  const auto it = entries_.find(frame_number);
  if (it == entries_.end()) return false;
  const std::string where = archive_ ? path_.string() + ": " + it->second : it->second;
  std::vector<uint8_t> bytes;
  if (archive_) {
    bytes = archive_->read(it->second);
  } else {
    std::ifstream in(it->second, std::ios::binary);
    if (!in) throw ScanError(where + ": cannot be read");
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (in.bad()) throw ScanError(where + ": cannot be read");
  }
  if (!has_image_signature(bytes, ImageFormat::png)) {
    throw ScanError(where + ": not a readable PNG image (it does not start with the PNG signature)");
  }
  if (const std::optional<ImageSize> size = png_size(bytes)) budget_.check(where, *size);
  // Grey 8- and 16-bit images (what annotations are) the fast way, any
  // other PNG through OpenCV.
  if (std::optional<GrayImage> gray = decode_gray_png(bytes, where, budget_.pixels())) {
    *width = gray->width;
    *height = gray->height;
    *pixels = std::move(gray->pixels);
    return true;
  }
  cv::Mat image;
  try {
    image = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& ex) {
    throw ScanError(where + ": not a readable PNG image (" + ex.what() + ")");
  }
  if (image.empty()) throw ScanError(where + ": not a readable PNG image");
  if (image.type() != CV_16UC1 && image.type() != CV_8UC1) {
    throw ScanError(where + ": expected an 8- or 16-bit single-channel PNG");
  }
  *width = static_cast<uint32_t>(image.cols);
  *height = static_cast<uint32_t>(image.rows);
  pixels->resize(size_t(image.cols) * image.rows);
  cv::Mat wide(image.rows, image.cols, CV_16UC1, pixels->data());
  image.convertTo(wide, CV_16UC1);
  return true;
}

FrameLabels::FrameLabels(const fs::path& dir, const std::string& scene)
    : labels_(LabelImageSet::find(dir, scene, "label-filt")),
      instances_(LabelImageSet::find(dir, scene, "instance-filt")) {}

void FrameLabels::read_into(uint32_t frame_number, Frame& frame, bool labels, bool instances) const {
  uint32_t w = 0, h = 0, iw = 0, ih = 0;
  const bool has_labels = labels && labels_ && labels_->read(frame_number, &frame.labels, &w, &h);
  const bool has_instances = instances && instances_ && instances_->read(frame_number, &frame.instances, &iw, &ih);
  if (has_labels && has_instances && (w != iw || h != ih)) {
    throw ScanError(instances_->path().string() + ": frame " + std::to_string(frame_number) + ": instance image " +
                    std::to_string(iw) + "x" + std::to_string(ih) + " differs from the label image's " +
                    std::to_string(w) + "x" + std::to_string(h));
  }
  frame.label_width = has_labels ? w : has_instances ? iw : 0;
  frame.label_height = has_labels ? h : has_instances ? ih : 0;
}

void FrameLabels::limit_pixels(const PixelBudget& budget) {
  for (LabelImageSet* set : {labels_.get(), instances_.get()}) {
    if (set) set->limit_pixels(budget);
  }
}

void FrameLabels::describe(ScanInfo& info) const {
  info.has_labels = labels_ && labels_->size() > 0;
  info.has_instances = instances_ && instances_->size() > 0;
  std::set<uint32_t> frames;
  for (const LabelImageSet* set : {labels_.get(), instances_.get()}) {
    if (!set) continue;
    for (uint32_t n : set->frame_numbers()) frames.insert(n);
  }
  info.labelled_frame_count = frames.size();
}

}  // namespace semfuse::host
