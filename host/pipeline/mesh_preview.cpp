#include "host/pipeline/mesh_preview.h"

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "engine/render/mesh_renderer.h"
#include "host/runtime/atomic_file.h"

namespace semfuse::host {

using Eigen::Vector3d;

namespace {

// Vertex colours times a Lambert term from a fixed light, so shape reads
// without colour (two-sided: scans see both sides).
std::vector<uint8_t> shaded_colors(const engine::TriangleMesh& mesh) {
  const Vector3d light = Vector3d(0.3, 0.5, 1.0).normalized();
  std::vector<uint8_t> out(mesh.vertex_count() * 3, 200);
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    double lambert = 1.0;
    if (mesh.normals.size() == 3 * mesh.vertex_count()) {
      const Vector3d n(mesh.normals[3 * v], mesh.normals[3 * v + 1], mesh.normals[3 * v + 2]);
      lambert = 0.35 + 0.65 * std::abs(n.dot(light));
    }
    for (int c = 0; c < 3; ++c) {
      const double base = mesh.colors.size() == 3 * mesh.vertex_count() ? mesh.colors[3 * v + c] : 200.0;
      out[3 * v + c] = static_cast<uint8_t>(std::clamp(base * lambert, 0.0, 255.0));
    }
  }
  return out;
}

// True when many vertices near the top face down: a room with a ceiling.
bool has_ceiling(const engine::TriangleMesh& mesh, double z_top, double height) {
  if (mesh.normals.size() != 3 * mesh.vertex_count() || mesh.vertex_count() == 0) return false;
  size_t down = 0;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (mesh.positions[3 * v + 2] > z_top - 0.1 * height && mesh.normals[3 * v + 2] < -0.7f) ++down;
  }
  return down > mesh.vertex_count() / 50;
}

}  // namespace

void write_mesh_preview(engine::vk::Context& context, const engine::TriangleMesh& mesh,
                        const std::filesystem::path& png, const PreviewOptions& options) {
  cv::Mat image(static_cast<int>(options.height), static_cast<int>(options.width), CV_8UC3, cv::Scalar(255, 255, 255));
  if (mesh.triangle_count() > 0) {
    Eigen::AlignedBox3d bounds;
    for (size_t v = 0; v < mesh.vertex_count(); ++v) {
      bounds.extend(Vector3d(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]));
    }
    const Vector3d size = bounds.sizes().cwiseMax(Vector3d::Constant(1e-3));
    const Vector3d centre = bounds.center();
    // Looking straight down, the mesh's longer side along the image's width.
    const bool wide = (size.x() >= size.y()) == (options.width >= options.height);
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    const Vector3d right = wide ? Vector3d::UnitX() : Vector3d::UnitY();
    const Vector3d forward = -Vector3d::UnitZ();
    const Vector3d down = forward.cross(right);
    pose.block<3, 1>(0, 0) = right;
    pose.block<3, 1>(0, 1) = down;
    pose.block<3, 1>(0, 2) = forward;
    const double extent_u = wide ? size.x() : size.y(), extent_v = wide ? size.y() : size.x();
    const double f = 1.2 * options.width;
    // Far enough that the whole footprint at floor level fits with a margin.
    const double to_floor = 1.08 * std::max(extent_u * f / options.width, extent_v * f / options.height);
    const double eye_z = bounds.min().z() + to_floor;
    pose.block<3, 1>(0, 3) = Vector3d(centre.x(), centre.y(), eye_z);

    engine::RenderCamera camera;
    camera.width = options.width;
    camera.height = options.height;
    camera.intrinsics = {static_cast<float>(f), static_cast<float>(f), 0.5f * (options.width - 1.0f),
                         0.5f * (options.height - 1.0f)};
    camera.camera_to_world = pose;
    // Cut the ceiling (and the walls' top) away so the room shows inside.
    const double cut_z = has_ceiling(mesh, bounds.max().z(), size.z()) ? bounds.min().z() + 0.85 * size.z()
                                                                        : bounds.max().z() + 1.0;
    camera.near_m = static_cast<float>(std::max(1e-3, eye_z - cut_z));
    camera.far_m = static_cast<float>(to_floor + 1.0);

    const std::vector<uint8_t> colors = shaded_colors(mesh);
    const std::vector<uint16_t> zeros(mesh.vertex_count(), 0);
    engine::LabelledMeshView view;
    view.positions = mesh.positions;
    view.colors = colors;
    view.labels = zeros;
    view.instances = zeros;
    view.indices = mesh.indices;
    const engine::RenderMesh gpu_mesh(context, view);
    engine::MeshRenderer renderer(context, options.width, options.height);
    const engine::RenderedView rendered = renderer.render(gpu_mesh, camera);
    for (size_t p = 0; p < rendered.pixel_count(); ++p) {
      if (rendered.depth[p] <= 0.0f) continue;
      uint8_t* px = image.ptr<uint8_t>() + 3 * p;  // OpenCV stores BGR
      px[0] = rendered.rgba[4 * p + 2];
      px[1] = rendered.rgba[4 * p + 1];
      px[2] = rendered.rgba[4 * p + 0];
    }
  }
  std::vector<uint8_t> bytes;
  if (!cv::imencode(".png", image, bytes)) throw std::runtime_error(png.string() + ": cannot encode the preview");
  write_file_atomically(png, std::string(bytes.begin(), bytes.end()));
}

}  // namespace semfuse::host
