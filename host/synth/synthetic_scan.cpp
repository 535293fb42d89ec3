#include "host/synth/synthetic_scan.h"

#include <opencv2/imgcodecs.hpp>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <system_error>

#include <nlohmann/json.hpp>

#include "engine/fusion/fusion_types.h"
#include "engine/render/mesh_renderer.h"
#include "host/runtime/atomic_file.h"
#include "host/runtime/output_folder.h"
#include "host/scan/scannet_annotations.h"
#include "host/scan/scannet_label_map.h"
#include "host/scan/sens_file.h"
#include "host/synth/camera_path.h"
#include "host/synth/observed_surface.h"
#include "host/synth/room_generator.h"
#include "host/synth/sensor_model.h"

namespace semfuse::host::synth {

namespace fs = std::filesystem;

namespace {

// ScanNet's depth camera at 640x480, scaled to the requested size; pixel
// centres on integers, so the image centre is at (w - 1) / 2.
engine::PinholeIntrinsics scannet_like_intrinsics(uint32_t width, uint32_t height) {
  const float s = static_cast<float>(width) / 640.0f;
  return {577.87f * s, 577.87f * s, 0.5f * (width - 1.0f), 0.5f * (height - 1.0f)};
}

// ScanNet's colour camera at 1296x968 (fx = fy = 1170.19, principal point
// (647.75, 483.75), as its scans' metadata give them), scaled to the
// requested size with pixel centres kept on integers. It sees the depth
// camera's field of view: 1170.19 / 1296 = 577.87 / 640.
engine::PinholeIntrinsics scannet_color_intrinsics(const ImageSize& size) {
  const float sx = static_cast<float>(size.width) / kScanNetColorSize.width;
  const float sy = static_cast<float>(size.height) / kScanNetColorSize.height;
  return {1170.19f * sx, 1170.19f * sy, (647.75f + 0.5f) * sx - 0.5f, (483.75f + 0.5f) * sy - 0.5f};
}

bool valid_size(uint32_t width, uint32_t height) { return width >= 16 && height >= 16 && width <= 4096 && height <= 4096; }

Eigen::Matrix4f intrinsic_matrix(const engine::PinholeIntrinsics& k) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m(0, 0) = k.fx;
  m(1, 1) = k.fy;
  m(0, 2) = k.cx;
  m(1, 2) = k.cy;
  return m;
}

// The label map: every raw category the generator uses, ids 1, 2, ...
ScanNetLabelMap synth_label_map(const SynthRoom& room) {
  std::map<std::string, uint32_t> vertex_counts;
  for (size_t v = 0; v < room.mesh.instances.size(); ++v) {
    ++vertex_counts[room.objects[room.mesh.instances[v] - 1].raw_category];
  }
  std::vector<LabelMapEntry> entries;
  uint32_t id = 1;
  for (const RawCategory& c : raw_categories()) {
    LabelMapEntry e;
    e.id = id++;
    e.raw_category = c.name;
    e.category = c.name;
    e.count = vertex_counts.count(c.name) ? vertex_counts[c.name] : 0;
    e.nyu40id = c.nyu40_id;
    entries.push_back(std::move(e));
  }
  return ScanNetLabelMap(std::move(entries));
}

ScanNetMesh scannet_mesh(const engine::TriangleMesh& m) {
  ScanNetMesh mesh;
  mesh.positions = m.positions;
  mesh.indices = m.indices;
  mesh.colors.reserve(m.vertex_count() * 4);
  for (size_t v = 0; v < m.vertex_count(); ++v) {
    mesh.colors.insert(mesh.colors.end(), {m.colors[3 * v], m.colors[3 * v + 1], m.colors[3 * v + 2], 255});
  }
  return mesh;
}

// The ground truth of `gt` (the observed part of the room): mesh, labels,
// segments and objects. Segment ids stay the room's (segs.json holds ids,
// not a range), so a segment none of whose vertices was seen is simply
// absent; an object none of whose vertices was seen gets no segment group.
// Object ids stay the room's too, as the instance-filt images use them.
// Returns the number of objects written.
size_t write_ground_truth(const fs::path& dir, const std::string& name, const LabelledMesh& gt,
                          const std::vector<SynthObject>& objects, const ScanNetLabelMap& label_map) {
  const ScanNetGroundTruthFiles files = scannet_ground_truth_paths(dir, name);
  const ScanNetMesh mesh = scannet_mesh(gt.mesh);
  write_scannet_mesh_ply(files.mesh, mesh);
  write_scannet_labels_ply(files.labels_mesh, mesh, gt.labels);

  ScanNetSegmentation segs = ScanNetSegmentation::for_scene(name);
  segs.seg_indices = gt.segments;
  write_scannet_segs_json(files.segs, segs);

  // One segment group per object, holding the segments of its vertices.
  std::vector<std::set<uint32_t>> object_segments(objects.size());
  for (size_t v = 0; v < gt.segments.size(); ++v) object_segments[gt.instances[v] - 1].insert(gt.segments[v]);
  ScanNetAggregation aggregation = ScanNetAggregation::for_scene(name);
  for (const SynthObject& o : objects) {
    if (object_segments[o.object_id].empty()) continue;
    ScanNetSegGroup g;
    g.id = o.object_id;
    g.object_id = o.object_id;
    g.segments.assign(object_segments[o.object_id].begin(), object_segments[o.object_id].end());
    g.label = o.raw_category;
    aggregation.seg_groups.push_back(std::move(g));
  }
  write_scannet_aggregation_json(files.aggregation, aggregation);
  write_scannet_label_map(files.label_map, label_map);
  return aggregation.seg_groups.size();
}

// The whole room, for completion scoring: NAME_complete.ply and .labels.ply,
// in the layout of the ground-truth mesh.
void write_complete_mesh(const fs::path& dir, const std::string& name, const LabelledMesh& room_mesh) {
  const ScanNetMesh mesh = scannet_mesh(room_mesh.mesh);
  write_scannet_mesh_ply(dir / (name + "_complete.ply"), mesh);
  write_scannet_labels_ply(dir / (name + "_complete.labels.ply"), mesh, room_mesh.labels);
}

// A float length as the decimal it was written as (0.04, not 0.0399999991).
double metres(float m) { return std::round(static_cast<double>(m) * 1e6) / 1e6; }

// NAME_synth.json: how the scan was made and how much of the room it saw
// (docs/ground-truth.md). No timings, so same options, same bytes.
void write_synth_record(const fs::path& path, const SynthOptions& options, const engine::TsdfParams& fused,
                        const SynthSummary& s) {
  nlohmann::ordered_json j;
  j["generator"] = "semfuse synth";
  j["scene"] = options.name;
  j["seed"] = options.seed;
  j["frames"] = s.frames;
  j["frame_step"] = options.frame_step;
  j["depth_size"] = {options.width, options.height};
  j["sensor_noise"] = options.sensor_noise;
  j["max_edge_m"] = metres(options.max_edge);
  j["observed_if"] = {{"min_pixels", 1}, {"depth_min_m", metres(fused.depth_min)},
                       {"depth_max_m", metres(fused.depth_max)}};
  j["complete"] = {{"mesh", options.name + "_complete.ply"}, {"vertices", s.complete_vertices},
                   {"triangles", s.complete_triangles}, {"objects", s.objects}, {"area_m2", s.complete_area_m2}};
  j["observed"] = {{"mesh", options.name + "_vh_clean_2.ply"}, {"vertices", s.vertices},
                   {"triangles", s.triangles},       {"objects", s.objects_observed},
                   {"area_m2", s.observed_area_m2},  {"area_share", s.observed_area_share()}};
  write_file_atomically(path, j.dump(2) + "\n");
}

// A rendering as the sensor models take it.
CleanView clean_view(const engine::RenderedView& view, const engine::PinholeIntrinsics& k, const Eigen::Matrix4d& pose) {
  CleanView clean;
  clean.width = view.width;
  clean.height = view.height;
  clean.depth = view.depth.data();
  clean.albedo = view.rgba.data();
  clean.instances = view.instance.data();
  clean.intrinsics = k;
  clean.camera_to_world = pose;
  return clean;
}

void write_png(const fs::path& path, const cv::Mat& image) {
  if (!cv::imwrite(path.string(), image)) throw std::runtime_error(path.string() + ": cannot write the image");
}

}  // namespace

std::unique_ptr<OutputFolder> open_synthetic_scan_folder(const SynthOptions& options) {
  if (options.frames < 1) throw std::invalid_argument("synth: --frames must be at least 1");
  if (options.frame_step < 1 || static_cast<int64_t>(options.frames) * options.frame_step > 200000) {
    throw std::invalid_argument("synth: --frame-step must be at least 1, and --frames times it at most 200000");
  }
  if (!valid_size(options.width, options.height) ||
      (options.color_size && !valid_size(options.color_size->width, options.color_size->height))) {
    throw std::invalid_argument("synth: image sizes must be between 16x16 and 4096x4096");
  }
  if (options.name.empty() || options.name.find('/') != std::string::npos || options.name == "." ||
      options.name == ".." || options.name == kStagingFolderName) {
    throw std::invalid_argument("synth: --name must be a plain folder name");
  }
  auto folder = std::make_unique<OutputFolder>(options.out_dir, OutputSet{"semfuse synth", {{options.name, true}}});
  // Asked under the lock, so no other run can make the answer wrong.
  const fs::path scene_dir = options.out_dir / options.name;
  if (fs::exists(scene_dir) && !options.overwrite) {
    throw std::runtime_error(scene_dir.string() + " already exists (use --force to replace it)");
  }
  return folder;
}

SynthSummary write_synthetic_scan(engine::vk::Context& context, const SynthOptions& options) {
  const std::unique_ptr<OutputFolder> folder = open_synthetic_scan_folder(options);
  return write_synthetic_scan(context, options, *folder);
}

SynthSummary write_synthetic_scan(engine::vk::Context& context, const SynthOptions& options, OutputFolder& folder) {
  // Written into the staging folder; whatever happens before publish(), a
  // half-written scan never shows (OutputFolder removes it).
  const fs::path partial = folder.staged(options.name);
  fs::create_directories(partial / "label-filt");
  fs::create_directories(partial / "instance-filt");

  RoomOptions room_options;
  room_options.max_edge = options.max_edge;
  const SynthRoom room = generate_room(options.seed, room_options);
  const ScanNetLabelMap label_map = synth_label_map(room);

  // ScanNet label id per object, for the label-filt images.
  std::vector<uint16_t> object_label_id(room.objects.size() + 1, 0);
  for (const LabelMapEntry& e : label_map.entries()) {
    for (const SynthObject& o : room.objects) {
      if (o.raw_category == e.raw_category) object_label_id[o.object_id + 1] = static_cast<uint16_t>(e.id);
    }
  }

  const engine::PinholeIntrinsics k = scannet_like_intrinsics(options.width, options.height);
  // The colour camera: the depth camera itself unless it has its own size.
  const ImageSize color_size = options.color_size.value_or(ImageSize{options.width, options.height});
  const engine::PinholeIntrinsics kc = options.color_size ? scannet_color_intrinsics(color_size) : k;
  SensHeader header;
  header.sensor_name = "semfuse synth";
  header.color_intrinsic = intrinsic_matrix(kc);
  header.depth_intrinsic = intrinsic_matrix(k);
  header.color_compression = SensColorCompression::jpeg;
  header.depth_compression = SensDepthCompression::zlib;
  header.depth_width = options.width;
  header.depth_height = options.height;
  header.color_width = color_size.width;
  header.color_height = color_size.height;
  header.depth_shift = 1000.0f;
  SensWriter sens(partial / (options.name + ".sens"), header, options.jpeg_quality);

  const auto& m = room.mesh;
  engine::LabelledMeshView view_mesh;
  view_mesh.positions = m.mesh.positions;
  view_mesh.colors = m.mesh.colors;
  view_mesh.labels = m.labels;
  view_mesh.instances = m.instances;
  view_mesh.indices = m.mesh.indices;
  const engine::RenderMesh gpu_mesh(context, view_mesh);
  // Triangle ids tell which triangles each frame saw (observed_surface.h).
  engine::MeshRenderer renderer(context, options.width, options.height, true);
  std::unique_ptr<engine::MeshRenderer> color_renderer;
  if (options.color_size) color_renderer = std::make_unique<engine::MeshRenderer>(context, color_size.width, color_size.height);
  const engine::TsdfParams fused;  // the depth range reconstruct integrates by default
  SurfaceObservations observations(m.mesh.triangle_count(), fused.depth_min, fused.depth_max);

  // Every frame_step-th pose of a path frames * frame_step long.
  const std::vector<Eigen::Matrix4d> path =
      handheld_path(room, options.frames * options.frame_step, options.seed ^ 0x7261636B);
  std::vector<Eigen::Matrix4d> poses;
  for (size_t i = 0; i < path.size(); i += static_cast<size_t>(options.frame_step)) poses.push_back(path[i]);
  DepthSensorModel depth_model;
  depth_model.enabled = options.sensor_noise;
  depth_model.baseline_focal = 0.075f * k.fx;
  engine::RenderedView view, color_view;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (options.interrupted && options.interrupted()) throw std::runtime_error("synth: interrupted");
    engine::RenderCamera camera;
    camera.width = options.width;
    camera.height = options.height;
    camera.intrinsics = k;
    camera.camera_to_world = poses[i];
    camera.near_m = 0.05f;
    camera.far_m = 20.0f;
    renderer.render(gpu_mesh, camera, view);
    // What the colour camera sees, from the same pose.
    const engine::RenderedView& seen = color_renderer ? color_view : view;
    if (color_renderer) {
      engine::RenderCamera color_camera = camera;
      color_camera.width = color_size.width;
      color_camera.height = color_size.height;
      color_camera.intrinsics = kc;
      color_renderer->render(gpu_mesh, color_camera, color_view);
    }

    const CleanView clean = clean_view(view, k, poses[i]);
    // One random stream per frame: frames do not depend on each other.
    Random rng(options.seed * 0x9E3779B97F4A7C15ull + i * 0xBF58476D1CE4E5B9ull + 1);
    const std::vector<uint16_t> depth = simulate_depth(clean, depth_model, rng);
    observations.add_frame(view.triangle, depth);
    const std::vector<uint8_t> rgb = simulate_color(clean_view(seen, kc, poses[i]), room, options.sensor_noise, rng);
    sens.add_frame(rgb, depth, poses[i], i * 33333, i * 33333);

    cv::Mat labels(static_cast<int>(seen.height), static_cast<int>(seen.width), CV_16UC1);
    cv::Mat instances(static_cast<int>(seen.height), static_cast<int>(seen.width), CV_8UC1);
    uint16_t* label_pixels = labels.ptr<uint16_t>();  // fresh Mats are continuous
    uint8_t* instance_pixels = instances.ptr<uint8_t>();
    for (size_t p = 0; p < seen.pixel_count(); ++p) {
      const uint16_t inst = seen.instance[p];
      label_pixels[p] = inst <= room.objects.size() ? object_label_id[inst] : 0;
      instance_pixels[p] = static_cast<uint8_t>(std::min<uint16_t>(inst, 255));
    }
    write_png(partial / "label-filt" / (std::to_string(i) + ".png"), labels);
    write_png(partial / "instance-filt" / (std::to_string(i) + ".png"), instances);
    if (options.progress) options.progress(i + 1, poses.size());
  }
  sens.finish();

  // The ground truth is what the frames saw; the whole room goes beside it.
  const std::vector<uint8_t> observed = observations.observed();
  const LabelledMesh gt = keep_triangles(m, observed);
  SynthSummary summary;
  summary.frames = poses.size();
  summary.objects = room.objects.size();
  summary.objects_observed = write_ground_truth(partial, options.name, gt, room.objects, label_map);
  write_complete_mesh(partial, options.name, m);
  summary.vertices = gt.mesh.vertex_count();
  summary.triangles = gt.mesh.triangle_count();
  summary.complete_vertices = m.mesh.vertex_count();
  summary.complete_triangles = m.mesh.triangle_count();
  summary.complete_area_m2 = triangle_area(m.mesh);
  summary.observed_area_m2 = triangle_area(m.mesh, observed);
  write_synth_record(partial / (options.name + "_synth.json"), options, fused, summary);

  if (!folder.publish(options.interrupted)) throw std::runtime_error("synth: interrupted");
  summary.scene_dir = folder.path() / options.name;
  return summary;
}

}  // namespace semfuse::host::synth
