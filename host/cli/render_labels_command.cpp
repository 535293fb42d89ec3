// semfuse render-labels OUT SCAN -o DIR: the labelled mesh of a semantic
// reconstruction rendered back into the scan's cameras (3D-consistent 2D
// labels), scored against the scan's label images next to the raw 2D input
// it was fused from (seed 002, Table 3).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>

#include "engine/render/mesh_renderer.h"
#include "engine/vk/context.h"
#include "host/cli/commands.h"
#include "host/cli/interrupt.h"
#include "host/cli/output_sets.h"
#include "host/cli/progress.h"
#include "host/cli/validation_status.h"
#include "host/io/ply_mesh_reader.h"
#include "host/io/vertex_labels.h"
#include "host/runtime/atomic_file.h"
#include "host/runtime/folder_lock.h"
#include "host/runtime/output_folder.h"
#include "host/scan/scan_source.h"
#include "host/segmenters/label_classes.h"
#include "host/segmenters/segmentation_score.h"
#include "host/segmenters/segmenter_factory.h"
#include "host/semantics/class_set.h"

namespace semfuse::host {
namespace {

namespace fs = std::filesystem;

constexpr const char* kAbout = R"(Renders the labelled mesh OUT/mesh.ply (from `semfuse reconstruct --semantics`)
from SCAN's camera poses with the headless rasterizer and writes, per
rendered frame, DIR/label/N.png (uint16 class ids, 0 = none) and
DIR/color/N.png (the class palette). When SCAN has 2D label images, scores
the projected labels against them (pixel accuracy, mean class accuracy,
mIoU) side by side with the raw 2D input the mesh was fused from, and writes
DIR/render_labels.json.)";

struct Scores {
  double pixel_accuracy = 0, mean_accuracy = 0, mean_iou = 0;
  nlohmann::json json;
};

Scores summarise(const SegmentationStats& s) {
  Scores out;
  out.pixel_accuracy = s.pixel_accuracy();
  out.mean_iou = s.mean_iou;
  double acc_sum = 0;
  int acc_classes = 0;
  nlohmann::json per_class = nlohmann::json::array();
  for (const ClassScore& c : s.classes) {
    const uint64_t gt = c.true_positives + c.false_negatives;
    nlohmann::json row = {{"id", c.id}, {"name", c.name}, {"ground_truth_pixels", gt}};
    if (gt > 0) {
      const double acc = static_cast<double>(c.true_positives) / gt;
      acc_sum += acc;
      ++acc_classes;
      row["accuracy"] = acc;
    }
    if (c.iou) row["iou"] = *c.iou;
    per_class.push_back(row);
  }
  out.mean_accuracy = acc_classes ? acc_sum / acc_classes : 0.0;
  out.json = {{"frames", s.frames},
              {"pixels", s.pixels},
              {"pixel_accuracy", out.pixel_accuracy},
              {"mean_class_accuracy", out.mean_accuracy},
              {"mean_iou", out.mean_iou},
              {"classes", per_class}};
  return out;
}

void write_png(const fs::path& path, const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) throw std::runtime_error(path.string() + ": cannot encode the image");
  write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

struct RenderLabelsArgs {
  std::string out, scan, dir;
  size_t every = 10;
  std::string classes, semantics;
  bool quiet = false;
};

int render_labels(const RenderLabelsArgs& args) {
  const fs::path out = args.out, scan_path = args.scan, dir = args.dir;
  const size_t stride = args.every;
  const bool quiet = args.quiet;
  std::string classes_spec = args.classes, semantics = args.semantics;
  const std::atomic<bool>& stop = install_interrupt_handler();
  // DIR checked, locked and ready to be written before any work; OUT held
  // against a run that would rewrite it while it is read (DIR's lock holds
  // it when they are one folder).
  OutputFolder folder(dir, rendered_label_outputs());
  std::optional<FolderLock> reading;
  if (fs::is_directory(out) && !fs::equivalent(out, dir)) reading.emplace(out, FolderLock::Mode::shared);

  // The reconstruction's own choices, where its report has them.
  nlohmann::json report;
  if (std::ifstream in(out / "report.json"); in) report = nlohmann::json::parse(in, nullptr, false);
  if (report.is_discarded()) throw ScanError((out / "report.json").string() + ": not valid JSON");
  const nlohmann::json sem_report = report.is_object() && report.contains("semantics") ? report["semantics"] : nullptr;
  if (classes_spec.empty()) classes_spec = sem_report.is_object() ? sem_report.value("classes", "scannet20") : "scannet20";
  if (semantics.empty() && sem_report.is_object()) semantics = sem_report.value("spec", "");
  const ClassSet classes = ClassSet::parse(classes_spec);

  VertexLabels labels;
  const fs::path mesh_path = out / "mesh.ply";
  if (!fs::exists(mesh_path)) throw ScanError(mesh_path.string() + ": no such file (run semfuse reconstruct --semantics first)");
  const engine::TriangleMesh mesh = read_ply(mesh_path, &labels);
  if (labels.ids.size() != mesh.vertex_count()) {
    throw ScanError(mesh_path.string() + ": its vertices carry no `label` property (not a labelled mesh)");
  }

  const std::unique_ptr<ScanSource> scan = open_scan(scan_path);
  const ScanInfo& info = scan->info();
  const std::optional<ScanNetLabelMap> label_map = find_scannet_label_map(scan_path);
  const bool scored = info.has_labels && label_map.has_value();
  std::unique_ptr<Segmenter> raw;
  if (scored && !semantics.empty()) {
    raw = usage_checked([&] { return make_segmenter(semantics, info, classes, &*label_map); });
  }

  engine::vk::ContextOptions context_options;
  context_options.log_device = !quiet;
  engine::vk::Context context(context_options);
  // The class palette; labels outside the set (a ground-truth mesh's
  // ceiling, say) render grey and score as no class.
  std::vector<uint8_t> palette(3 * mesh.vertex_count(), 128);
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    const auto k = classes.index_of(labels.ids[v]);
    if (labels.ids[v] == 0) {
      palette[3 * v] = palette[3 * v + 1] = palette[3 * v + 2] = 0;
    } else if (k) {
      for (int c = 0; c < 3; ++c) palette[3 * v + c] = classes[*k].color[c];
    }
  }
  const std::vector<uint16_t> no_instances(mesh.vertex_count(), 0);
  engine::LabelledMeshView view;
  view.positions = mesh.positions;
  view.colors = palette;
  view.labels = labels.ids;
  view.instances = no_instances;
  view.indices = mesh.indices;
  const engine::RenderMesh gpu_mesh(context, view);

  fs::create_directories(folder.staged("label"));
  fs::create_directories(folder.staged("color"));
  std::unique_ptr<engine::MeshRenderer> renderer;
  const LabelClassTable by_scannet_id =
      label_map ? LabelClassTable::from_scannet_ids(*label_map, classes) : LabelClassTable::from_class_ids(classes);
  SegmentationScore projected_score(classes), raw_score(classes);
  Progress progress("rendering", quiet);
  size_t rendered = 0;
  const size_t total = (info.frame_count + stride - 1) / stride;
  for (size_t pos = 0; pos < info.frame_count; pos += stride) {
    if (stop.load()) {
      std::fprintf(stderr, "semfuse render-labels: interrupted after %zu frames; nothing written to %s\n", rendered,
                   dir.string().c_str());
      return 130;
    }
    const Frame frame = scan->read_frame(pos);
    progress.update(pos / stride + 1, total);
    if (!frame.pose_valid) continue;
    // Render at the label images' resolution when there are any (the
    // depth camera scaled to it: same field of view), else at depth's.
    const bool at_labels = scored && frame.label_width > 0;
    const uint32_t w = at_labels ? frame.label_width : frame.width;
    const uint32_t h = at_labels ? frame.label_height : frame.height;
    const float sx = static_cast<float>(w) / frame.width, sy = static_cast<float>(h) / frame.height;
    engine::RenderCamera camera;
    camera.width = w;
    camera.height = h;
    camera.intrinsics = {frame.intrinsics.fx * sx, frame.intrinsics.fy * sy, (frame.intrinsics.cx + 0.5f) * sx - 0.5f,
                         (frame.intrinsics.cy + 0.5f) * sy - 0.5f};
    camera.camera_to_world = frame.camera_to_world;
    if (!renderer || renderer->width() != w || renderer->height() != h) {
      renderer = std::make_unique<engine::MeshRenderer>(context, w, h);
    }
    const engine::RenderedView image = renderer->render(gpu_mesh, camera);
    cv::Mat label_png(static_cast<int>(h), static_cast<int>(w), CV_16UC1);
    cv::Mat color_png(static_cast<int>(h), static_cast<int>(w), CV_8UC3);
    std::vector<int16_t> projected(image.pixel_count(), LabelClassTable::kNoClass);
    for (size_t p = 0; p < image.pixel_count(); ++p) {
      label_png.ptr<uint16_t>()[p] = image.label[p];
      for (int c = 0; c < 3; ++c) color_png.ptr<uint8_t>()[3 * p + c] = image.rgba[4 * p + 2 - c];  // BGR
      if (const auto k = classes.index_of(image.label[p]); k && image.label[p] != 0) projected[p] = static_cast<int16_t>(*k);
    }
    write_png(folder.staged("label") / (std::to_string(frame.index) + ".png"), label_png);
    write_png(folder.staged("color") / (std::to_string(frame.index) + ".png"), color_png);
    if (at_labels) {
      const std::vector<int16_t> truth = by_scannet_id.classes_of(frame.labels, scan_path.string() + " frame " +
                                                                                   std::to_string(frame.index));
      projected_score.add_labels(projected, truth);
      if (raw) raw_score.add(raw->segment(frame, pos), truth, w, h);
    }
    ++rendered;
  }
  progress.finish();

  nlohmann::json result = {{"mesh", fs::absolute(mesh_path).string()},
                           {"scan", fs::absolute(scan_path).string()},
                           {"classes", classes.name()},
                           {"every", stride},
                           {"frames_rendered", rendered}};
  if (scored) {
    const Scores p = summarise(projected_score.stats());
    result["projected"] = p.json;
    std::printf("%-22s %10s %10s %10s\n", "labels", "pixel acc", "mAcc", "mIoU");
    std::printf("%-22s %10.3f %10.3f %10.3f\n", "projected from 3D", p.pixel_accuracy, p.mean_accuracy, p.mean_iou);
    if (raw) {
      const Scores r = summarise(raw_score.stats());
      result["raw_2d"] = r.json;
      result["raw_2d"]["source"] = raw->describe();
      std::printf("%-22s %10.3f %10.3f %10.3f\n", "raw 2D input", r.pixel_accuracy, r.mean_accuracy, r.mean_iou);
    }
  } else if (!quiet) {
    std::fprintf(stderr, "semfuse render-labels: %s has no 2D label images (or no label map): nothing to score\n",
                 scan_path.string().c_str());
  }
  write_file_atomically(folder.staged("render_labels.json"), result.dump(2) + "\n");
  if (!folder.publish([&] { return stop.load(); })) {
    std::fprintf(stderr, "semfuse render-labels: interrupted; nothing written to %s\n", dir.string().c_str());
    return 130;
  }
  if (!quiet) std::fprintf(stderr, "semfuse render-labels: %zu frames -> %s\n", rendered, dir.string().c_str());
  return exit_status_after_validation(context, 0);
}

}  // namespace

void add_render_labels_command(CommandLine& semfuse) {
  auto args = std::make_shared<RenderLabelsArgs>();
  CLI::App& cmd =
      semfuse.add_command("render-labels", "render a labelled mesh into the scan's cameras, score the 2D labels",
                          kAbout, [args] { return render_labels(*args); });
  cmd.add_option("OUT", args->out, "the output folder of `semfuse reconstruct --semantics` holding mesh.ply")
      ->required();
  cmd.add_option("SCAN", args->scan, "the scan whose cameras to render from")->required();
  cmd.add_option("-o,--output", args->dir, "output folder, created if needed")->type_name("DIR")->required();
  cmd.add_option("--every", args->every, "render every K-th frame")
      ->type_name("K")
      ->check(in_range<size_t>(1, 1000000));
  cmd.add_option("--classes", args->classes, "the mesh's class set (default: OUT/report.json's, else scannet20)")
      ->type_name("SET");
  cmd.add_option("--semantics", args->semantics, "the raw 2D input to compare with (default: OUT/report.json's)")
      ->type_name("SPEC");
  cmd.add_flag("--quiet", args->quiet, "no progress output");
}

}  // namespace semfuse::host
