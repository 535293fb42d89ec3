#include "host/cli/reconstruct_report.h"

#include "engine/vk/context.h"
#include "host/crf/crf_setup.h"
#include "host/runtime/peak_memory.h"
#include "host/version.h"

namespace semfuse::host {

nlohmann::json ReconstructReport::parameters() const {
  const engine::TsdfParams& tsdf = options_.tsdf;
  return {{"voxel_size", tsdf.voxel_size},
          {"trunc_voxels", tsdf.truncation_voxels},
          {"truncation_m", tsdf.truncation()},
          {"depth_min", tsdf.depth_min},
          {"depth_max", tsdf.depth_max},
          {"max_weight", tsdf.max_weight},
          {"gc_every_frames", tsdf.gc_every_frames},
          {"frames", settings_.frames.empty() ? "all" : settings_.frames}};
}

nlohmann::json ReconstructReport::semantics() const {
  const SemanticOptions& sem = *options_.semantics;
  nlohmann::json section = {{"spec", settings_.semantics},
                            {"source", sem.segmenter->describe()},
                            {"classes", settings_.classes},
                            {"class_count", sem.classes.size()},
                            {"weights", sem.naive_weights ? "naive" : "adaptive"},
                            {"depth_weight", sem.depth_weight.to_string()},
                            {"depth_weight_origin", settings_.depth_weight_origin},
                            {"band_voxels", sem.band_voxels},
                            {"bytes_per_voxel", result_.semantic_bytes_per_voxel},
                            {"color", color_mode_name(settings_.colors)}};
  if (result_.crf_stats) section["crf"] = crf_report(*options_.crf, *result_.crf_stats, settings_.crf_confusion);
  if (result_.segmenter_stats) {
    section["source_2d"] = {{"frames", result_.segmenter_stats->frames},
                            {"mean_iou", result_.segmenter_stats->mean_iou},
                            {"pixel_accuracy", result_.segmenter_stats->pixel_accuracy()}};
  }
  return section;
}

nlohmann::json ReconstructReport::glb_extras() const {
  nlohmann::json extras = {{"parameters", parameters()}};
  if (options_.semantics) extras["semantics"] = semantics();
  return extras;
}

nlohmann::json ReconstructReport::report(const engine::vk::Context& context) const {
  nlohmann::json report;
  report["semfuse_version"] = kVersion;
  report["scan"] = std::filesystem::absolute(settings_.scan).string();
  report["layout"] = settings_.layout;
  report["device"] = context.device_name();
  report["device_type"] = engine::vk::device_type_name(context.device_summary().type);
  report["parameters"] = parameters();
  if (options_.semantics) report["semantics"] = semantics();
  if (result_.crf_stats) {
    report["crf"] = crf_report_with_timings(*options_.crf, *result_.crf_stats, settings_.crf_confusion);
    report["semantics"]["crf"] = report["crf"];
  }
  report["frames"] = {
      {"total", result_.frames_total}, {"integrated", result_.frames_integrated}, {"skipped", result_.frames_skipped}};
  report["timings_ms"] = result_.timings.to_json();
  report["mesh"] = {{"vertices", result_.mesh.vertex_count()}, {"triangles", result_.mesh.triangle_count()}};
  report["volume"] = {{"blocks", result_.live_blocks},
                      {"bytes", result_.volume_bytes},
                      {"out_of_range_blocks", result_.out_of_range_blocks}};
  report["memory"] = peak_memory_report(context);
  report["warnings"] = result_.warnings;
  report["memory"]["budget_bytes"] = result_.memory_budget_bytes;
  report["memory"]["frames_in_flight_bytes"] = result_.frames_in_flight_bytes;
  return report;
}

}  // namespace semfuse::host
