// engine/render against its CPU twin (tests/reference/ray_caster): a
// furnished box room from several cameras at two sizes, depth within 1 mm on
// at least 99% of pixels, identical labels and instances away from
// silhouette edges, close colour; and the conventions one by one: pixel
// centres on integer coordinates, flat labels from each triangle's first
// vertex, back faces, near and far planes, empty views, repeatability, size
// limits and bad input, a mesh of a million vertices.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/render/mesh_renderer.h"
#include "engine/vk/context.h"
#include "tests/reference/ray_caster.h"
#include "host/simulation/camera.h"
#include "tests/support/gpu.h"

namespace semfuse::test {
namespace {

using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

// A labelled mesh built from primitives, each with its own label, instance
// and base colour; vertex colours vary with position so interpolation shows.
struct SceneMesh {
  std::vector<float> positions;
  std::vector<uint8_t> colors;
  std::vector<uint16_t> labels, instances;
  std::vector<uint32_t> indices;

  engine::LabelledMeshView view() const { return {positions, colors, labels, instances, indices}; }

  uint32_t vertex(const Vector3d& p, uint16_t label, uint16_t instance, const Vector3d& rgb) {
    const uint32_t index = static_cast<uint32_t>(labels.size());
    for (int a = 0; a < 3; ++a) {
      positions.push_back(static_cast<float>(p[a]));
      const double shade = 0.75 + 0.25 * std::sin(7.0 * p.x() + 3.0 * p.y() + 5.0 * p.z() + 2.0 * a);
      colors.push_back(static_cast<uint8_t>(std::clamp(255.0 * rgb[a] * shade, 0.0, 255.0)));
    }
    labels.push_back(label);
    instances.push_back(instance);
    return index;
  }
  void triangle(uint32_t a, uint32_t b, uint32_t c) { indices.insert(indices.end(), {a, b, c}); }

  // corner + s * eu + t * ev for s, t in [0, 1], split into nu x nv quads.
  void patch(const Vector3d& corner, const Vector3d& eu, const Vector3d& ev, int nu, int nv, uint16_t label,
             uint16_t instance, const Vector3d& rgb) {
    const uint32_t first = static_cast<uint32_t>(labels.size());
    for (int j = 0; j <= nv; ++j) {
      for (int i = 0; i <= nu; ++i) vertex(corner + eu * (double(i) / nu) + ev * (double(j) / nv), label, instance, rgb);
    }
    for (int j = 0; j < nv; ++j) {
      for (int i = 0; i < nu; ++i) {
        const uint32_t a = first + j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
        triangle(a, b, d);
        triangle(a, d, c);
      }
    }
  }

  // A box rotated by `yaw` about the vertical through its centre.
  void box(const Vector3d& center, const Vector3d& half, double yaw, uint16_t label, uint16_t instance,
           const Vector3d& rgb) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
    const Vector3d x = r * Vector3d(2 * half.x(), 0, 0), y = r * Vector3d(0, 2 * half.y(), 0),
                   z = Vector3d(0, 0, 2 * half.z());
    const Vector3d o = center - (x + y + z) / 2;
    patch(o, x, y, 1, 1, label, instance, rgb);
    patch(o + z, x, y, 2, 2, label, instance, rgb);
    patch(o, x, z, 2, 1, label, instance, rgb);
    patch(o + y, x, z, 2, 1, label, instance, rgb);
    patch(o, y, z, 2, 1, label, instance, rgb);
    patch(o + x, y, z, 2, 1, label, instance, rgb);
  }

  void sphere(const Vector3d& c, double radius, int slices, int stacks, uint16_t label, uint16_t instance,
              const Vector3d& rgb) {
    const uint32_t first = static_cast<uint32_t>(labels.size());
    for (int j = 0; j <= stacks; ++j) {
      const double theta = kPi * j / stacks;
      for (int i = 0; i <= slices; ++i) {
        const double phi = 2 * kPi * i / slices;
        vertex(c + radius * Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)),
               label, instance, rgb);
      }
    }
    for (int j = 0; j < stacks; ++j) {
      for (int i = 0; i < slices; ++i) {
        const uint32_t a = first + j * (slices + 1) + i, b = a + 1, cc = a + slices + 1, d = cc + 1;
        if (j > 0) triangle(a, cc, b);
        if (j < stacks - 1) triangle(b, cc, d);
      }
    }
  }

  // A vertical capped cylinder standing on `base`.
  void cylinder(const Vector3d& base, double radius, double height, int slices, uint16_t label, uint16_t instance,
                const Vector3d& rgb) {
    const uint32_t first = static_cast<uint32_t>(labels.size());
    for (int i = 0; i < slices; ++i) {
      const double phi = 2 * kPi * i / slices;
      const Vector3d rim = base + radius * Vector3d(std::cos(phi), std::sin(phi), 0);
      vertex(rim, label, instance, rgb);
      vertex(rim + Vector3d(0, 0, height), label, instance, rgb);
    }
    const uint32_t bottom = vertex(base, label, instance, rgb);
    const uint32_t top = vertex(base + Vector3d(0, 0, height), label, instance, rgb);
    for (int i = 0; i < slices; ++i) {
      const uint32_t a = first + 2 * i, b = first + 2 * ((i + 1) % slices);
      triangle(a, b, b + 1);
      triangle(a, b + 1, a + 1);
      triangle(bottom, b, a);
      triangle(top, a + 1, b + 1);
    }
  }
};

// A 4 x 3 x 2.6 m room: floor (two large triangles, so perspective-correct
// interpolation matters), ceiling and walls as grids, a cabinet, a table with
// a ball on it, a cylinder and a small box, each its own instance.
SceneMesh furnished_room() {
  SceneMesh m;
  const double lx = 4.0, ly = 3.0, lz = 2.6;
  m.patch({0, 0, 0}, {lx, 0, 0}, {0, ly, 0}, 1, 1, 2, 1, {0.6, 0.5, 0.4});
  m.patch({0, 0, lz}, {0, ly, 0}, {lx, 0, 0}, 4, 3, 22, 2, {0.9, 0.9, 0.85});
  m.patch({0, 0, 0}, {lx, 0, 0}, {0, 0, lz}, 4, 2, 1, 3, {0.8, 0.7, 0.6});
  m.patch({0, ly, 0}, {0, 0, lz}, {lx, 0, 0}, 4, 2, 1, 4, {0.7, 0.8, 0.6});
  m.patch({0, 0, 0}, {0, 0, lz}, {0, ly, 0}, 3, 2, 1, 5, {0.6, 0.7, 0.8});
  m.patch({lx, 0, 0}, {0, ly, 0}, {0, 0, lz}, 3, 2, 1, 6, {0.8, 0.6, 0.7});
  m.box({0.8, 2.3, 0.45}, {0.3, 0.25, 0.45}, 0.3, 3, 7, {0.5, 0.3, 0.2});
  m.box({2.5, 1.0, 0.36}, {0.6, 0.4, 0.36}, -0.2, 7, 8, {0.4, 0.25, 0.1});
  m.sphere({2.5, 1.0, 0.97}, 0.25, 24, 16, 40, 9, {0.9, 0.2, 0.2});
  m.cylinder({3.3, 2.4, 0.0}, 0.2, 1.0, 24, 39, 10, {0.2, 0.6, 0.9});
  m.box({1.5, 0.6, 0.15}, {0.15, 0.15, 0.15}, 0.7, 29, 11, {0.3, 0.8, 0.3});
  return m;
}

// A camera at `eye` looking at `target`, image up towards +z, with unequal
// focal lengths and a principal point off the image centre.
engine::RenderCamera camera_at(uint32_t w, uint32_t h, const Vector3d& eye, const Vector3d& target) {
  engine::RenderCamera c;
  c.width = w;
  c.height = h;
  const float f = 0.72f * static_cast<float>(w);
  c.intrinsics = {f, 1.01f * f, 0.5f * (w - 1) + 0.37f, 0.5f * (h - 1) - 0.61f};
  c.camera_to_world = simulation::look_at(eye, target);
  c.near_m = 0.1f;
  c.far_m = 10.0f;
  return c;
}

std::vector<engine::RenderCamera> room_cameras(uint32_t w, uint32_t h) {
  return {camera_at(w, h, {0.4, 0.4, 1.5}, {2.5, 1.5, 0.7}), camera_at(w, h, {3.6, 0.3, 1.8}, {1.5, 2.0, 0.5}),
          camera_at(w, h, {2.0, 2.6, 1.3}, {2.5, 1.0, 0.9}), camera_at(w, h, {1.0, 1.5, 2.4}, {2.0, 1.4, 0.0}),
          camera_at(w, h, {3.7, 2.8, 0.5}, {0.5, 0.5, 1.2})};
}

struct Comparison {
  size_t pixels = 0;
  size_t depth_ok = 0;   // both empty, or both hit with |dz| <= 1 mm
  size_t interior = 0;   // reference pixel whose 3x3 neighbourhood is all hits of one instance
  size_t label_mismatches = 0, instance_mismatches = 0;
  size_t color_close = 0;  // interior pixels with every channel within 2
  int max_color_diff = 0;  // over interior pixels
  double max_interior_depth_error = 0;
};

Comparison compare(const engine::RenderedView& gpu, const engine::RenderedView& ref) {
  Comparison c;
  EXPECT_EQ(gpu.width, ref.width);
  EXPECT_EQ(gpu.height, ref.height);
  const int w = static_cast<int>(ref.width), h = static_cast<int>(ref.height);
  c.pixels = ref.pixel_count();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t p = size_t(v) * w + u;
      const bool gpu_hit = gpu.depth[p] > 0, ref_hit = ref.depth[p] > 0;
      if (gpu_hit == ref_hit && (!ref_hit || std::abs(gpu.depth[p] - ref.depth[p]) <= 1e-3f)) ++c.depth_ok;
      if (!ref_hit || u == 0 || v == 0 || u == w - 1 || v == h - 1) continue;
      bool interior = true;
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const size_t q = size_t(v + dv) * w + (u + du);
          interior = interior && ref.depth[q] > 0 && ref.instance[q] == ref.instance[p];
        }
      }
      if (!interior) continue;
      ++c.interior;
      if (gpu.label[p] != ref.label[p]) ++c.label_mismatches;
      if (gpu.instance[p] != ref.instance[p]) ++c.instance_mismatches;
      c.max_interior_depth_error = std::max(c.max_interior_depth_error, double(std::abs(gpu.depth[p] - ref.depth[p])));
      int diff = 0;
      for (int k = 0; k < 4; ++k) diff = std::max(diff, std::abs(int(gpu.rgba[4 * p + k]) - int(ref.rgba[4 * p + k])));
      c.max_color_diff = std::max(c.max_color_diff, diff);
      if (diff <= 2) ++c.color_close;
    }
  }
  return c;
}

void expect_matches(const engine::RenderedView& gpu, const engine::RenderedView& ref, const std::string& what,
                    double min_interior_fraction) {
  const Comparison c = compare(gpu, ref);
  std::printf("%s: depth ok %.4f, interior %zu of %zu, max interior depth error %.2e m, colour close %.4f (max %d)\n",
              what.c_str(), double(c.depth_ok) / c.pixels, c.interior, c.pixels, c.max_interior_depth_error,
              c.interior ? double(c.color_close) / c.interior : 0.0, c.max_color_diff);
  EXPECT_GE(double(c.depth_ok), 0.99 * c.pixels) << what;
  // The label comparison must not pass for want of pixels to compare.
  EXPECT_GE(double(c.interior), min_interior_fraction * c.pixels) << what;
  EXPECT_EQ(c.label_mismatches, 0u) << what;
  EXPECT_EQ(c.instance_mismatches, 0u) << what;
  EXPECT_LE(c.max_interior_depth_error, 1e-3) << what;
  EXPECT_GE(double(c.color_close), 0.99 * c.interior) << what;
  EXPECT_LE(c.max_color_diff, 16) << what;
}

bool all_zero(const engine::RenderedView& v) {
  auto zero = [](const auto& xs) { return std::all_of(xs.begin(), xs.end(), [](auto x) { return x == 0; }); };
  return zero(v.depth) && zero(v.rgba) && zero(v.label) && zero(v.instance) && zero(v.triangle);
}

class Renderer : public GpuTest {
 protected:
  void compare_room(uint32_t w, uint32_t h) {
    const SceneMesh scene = furnished_room();
    const engine::RenderMesh mesh(ctx(), scene.view());
    const reference::RayCaster caster(scene.view());
    engine::MeshRenderer renderer(ctx(), w, h);
    const auto cameras = room_cameras(w, h);
    for (size_t i = 0; i < cameras.size(); ++i) {
      const engine::RenderedView gpu = renderer.render(mesh, cameras[i]);
      const engine::RenderedView ref = caster.render(cameras[i]);
      expect_matches(gpu, ref, std::to_string(w) + "x" + std::to_string(h) + " camera " + std::to_string(i), 0.6);
    }
  }
};

TEST_F(Renderer, MatchesRayCasterAt160x120) { compare_room(160, 120); }

TEST_F(Renderer, MatchesRayCasterAt320x240) { compare_room(320, 240); }

// Triangle ids (gl_PrimitiveID + 1) name the ray caster's triangle inside
// every triangle, are 0 exactly where there is no surface, and leave the
// other images byte for byte what the plain renderer draws.
TEST_F(Renderer, TriangleIdsMatchTheRayCaster) {
  if (!ctx().limits().fragment_primitive_id) GTEST_SKIP() << "no geometryShader feature on this device";
  const SceneMesh scene = furnished_room();
  const engine::RenderMesh mesh(ctx(), scene.view());
  const reference::RayCaster caster(scene.view());
  const uint32_t w = 160, h = 120;
  engine::MeshRenderer plain(ctx(), w, h);
  engine::MeshRenderer with_ids(ctx(), w, h, true);
  EXPECT_TRUE(with_ids.triangle_ids());
  EXPECT_TRUE(plain.render(mesh, room_cameras(w, h)[0]).triangle.empty());
  for (const engine::RenderCamera& camera : room_cameras(w, h)) {
    const engine::RenderedView gpu = with_ids.render(mesh, camera);
    const engine::RenderedView ref = caster.render(camera);
    const engine::RenderedView base = plain.render(mesh, camera);
    ASSERT_EQ(gpu.triangle.size(), gpu.pixel_count());
    EXPECT_EQ(std::memcmp(gpu.depth.data(), base.depth.data(), gpu.depth.size() * sizeof(float)), 0);
    EXPECT_EQ(gpu.rgba, base.rgba);
    EXPECT_EQ(gpu.label, base.label);
    EXPECT_EQ(gpu.instance, base.instance);
    size_t interior = 0, mismatches = 0, empty_mismatches = 0;
    for (uint32_t v = 1; v + 1 < h; ++v) {
      for (uint32_t u = 1; u + 1 < w; ++u) {
        const size_t p = size_t(v) * w + u;
        empty_mismatches += (gpu.triangle[p] == 0) != (gpu.depth[p] == 0.0f);
        bool inside = ref.triangle[p] != 0;
        for (int dv = -1; dv <= 1 && inside; ++dv) {
          for (int du = -1; du <= 1; ++du) inside = inside && ref.triangle[size_t(v + dv) * w + (u + du)] == ref.triangle[p];
        }
        if (!inside) continue;
        ++interior;
        mismatches += gpu.triangle[p] != ref.triangle[p];
      }
    }
    EXPECT_GE(interior, w * h / 4);  // the comparison must not pass for want of pixels
    EXPECT_EQ(mismatches, 0u);
    EXPECT_EQ(empty_mismatches, 0u);
  }
}

TEST_F(Renderer, ClipsAtNearAndFarPlanesLikeTheRayCaster) {
  const SceneMesh scene = furnished_room();
  const engine::RenderMesh mesh(ctx(), scene.view());
  const reference::RayCaster caster(scene.view());
  engine::MeshRenderer renderer(ctx(), 160, 120);
  engine::RenderCamera camera = camera_at(160, 120, {0.4, 0.4, 1.5}, {2.5, 1.5, 0.7});
  camera.near_m = 1.2f;  // cuts through the floor and the small box
  camera.far_m = 3.0f;   // the far walls drop out
  const engine::RenderedView gpu = renderer.render(mesh, camera);
  const engine::RenderedView ref = caster.render(camera);
  size_t empty = 0;
  for (float d : ref.depth) empty += d == 0;
  EXPECT_GT(empty, ref.pixel_count() / 10) << "the planes should cut part of the view away";
  for (float d : gpu.depth) {
    if (d > 0) {
      EXPECT_GE(d, camera.near_m - 1e-4f);
      EXPECT_LE(d, camera.far_m + 1e-4f);
    }
  }
  expect_matches(gpu, ref, "near/far", 0.3);
}

// A square whose edges project to u = 10.25 and 20.25, v = 5.25 and 12.25:
// with pixel centres on integers it covers columns 11..20 and rows 6..12,
// where a half-pixel error would move every edge by one pixel.
TEST_F(Renderer, PixelCentresSitOnIntegerCoordinates) {
  engine::RenderCamera camera;
  camera.width = 40;
  camera.height = 30;
  camera.intrinsics = {50.0f, 40.0f, 17.0f, 11.0f};
  const double z = 2.0;
  auto x_at = [&](double u) { return (u - camera.intrinsics.cx) * z / camera.intrinsics.fx; };
  auto y_at = [&](double v) { return (v - camera.intrinsics.cy) * z / camera.intrinsics.fy; };
  SceneMesh m;
  m.patch({x_at(10.25), y_at(5.25), z}, {x_at(20.25) - x_at(10.25), 0, 0}, {0, y_at(12.25) - y_at(5.25), 0}, 1, 1, 5,
          1, {0.5, 0.5, 0.5});
  const engine::RenderMesh mesh(ctx(), m.view());
  engine::MeshRenderer renderer(ctx(), camera.width, camera.height);
  const engine::RenderedView gpu = renderer.render(mesh, camera);
  const engine::RenderedView ref = reference::RayCaster(m.view()).render(camera);
  for (uint32_t v = 0; v < camera.height; ++v) {
    for (uint32_t u = 0; u < camera.width; ++u) {
      const size_t p = size_t(v) * camera.width + u;
      const bool inside = u >= 11 && u <= 20 && v >= 6 && v <= 12;
      EXPECT_EQ(gpu.depth[p] > 0, inside) << "pixel " << u << ", " << v;
      EXPECT_EQ(ref.depth[p] > 0, inside) << "reference pixel " << u << ", " << v;
      if (inside) {
        EXPECT_NEAR(gpu.depth[p], z, 1e-5);
        EXPECT_EQ(gpu.label[p], 5);
      }
    }
  }
}

// Two triangles of a quad whose four vertices carry different labels,
// instances and colours: each triangle shows its first vertex's label and
// instance, the colour interpolates all three.
TEST_F(Renderer, LabelsComeFromEachTrianglesFirstVertex) {
  SceneMesh m;
  const uint32_t a = m.vertex({-1, -1, 2}, 10, 1, {1, 0, 0});
  const uint32_t b = m.vertex({1, -1, 2}, 20, 2, {0, 1, 0});
  const uint32_t c = m.vertex({1, 1, 2}, 30, 3, {0, 0, 1});
  const uint32_t d = m.vertex({-1, 1, 2}, 40, 4, {1, 1, 1});
  m.triangle(a, b, c);  // label 10
  m.triangle(c, d, a);  // label 30
  engine::RenderCamera camera;
  camera.width = 64;
  camera.height = 48;
  camera.intrinsics = {30.0f, 30.0f, 31.5f, 23.5f};
  const engine::RenderMesh mesh(ctx(), m.view());
  engine::MeshRenderer renderer(ctx(), camera.width, camera.height);
  const engine::RenderedView gpu = renderer.render(mesh, camera);
  const engine::RenderedView ref = reference::RayCaster(m.view()).render(camera);
  // With fx = fy and the camera at the origin, pixels with u - cx > v - cy
  // lie in the first triangle (x > y), the others in the second.
  size_t first = 0, second = 0, covered = 0;
  for (uint32_t v = 0; v < camera.height; ++v) {
    for (uint32_t u = 0; u < camera.width; ++u) {
      const size_t p = size_t(v) * camera.width + u;
      if (gpu.depth[p] == 0) continue;
      ++covered;
      const double side = (u - camera.intrinsics.cx) - (v - camera.intrinsics.cy);
      if (std::abs(side) < 1.0) continue;  // the shared diagonal
      const bool in_first = side > 0;
      EXPECT_EQ(gpu.label[p], in_first ? 10 : 30) << "pixel " << u << ", " << v;
      EXPECT_EQ(gpu.instance[p], in_first ? 1 : 3) << "pixel " << u << ", " << v;
      (in_first ? first : second) += 1;
    }
  }
  EXPECT_GT(first, covered / 3);
  EXPECT_GT(second, covered / 3);
  // Label identical to the ray caster's off the shared diagonal.
  const Comparison cmp = compare(gpu, ref);
  EXPECT_EQ(cmp.label_mismatches, 0u);
  EXPECT_GT(cmp.interior, covered / 2);
  EXPECT_GE(double(cmp.color_close), 0.99 * cmp.interior);
}

// One triangle seen from both sides: it is counter-clockwise from one camera
// and clockwise from the other, and both see it.
TEST_F(Renderer, BackFacesAreRendered) {
  SceneMesh m;
  m.triangle(m.vertex({-1, -1, 2}, 3, 1, {1, 1, 1}), m.vertex({1, -1, 2}, 3, 1, {1, 1, 1}),
             m.vertex({0, 1, 2}, 3, 1, {1, 1, 1}));
  engine::RenderCamera front;
  front.width = 32;
  front.height = 24;
  front.intrinsics = {20.0f, 20.0f, 15.5f, 11.5f};
  engine::RenderCamera back = front;
  back.camera_to_world.topLeftCorner<3, 3>() = Eigen::Vector3d(-1, 1, -1).asDiagonal();  // half a turn about y
  back.camera_to_world(2, 3) = 4.0;
  const engine::RenderMesh mesh(ctx(), m.view());
  engine::MeshRenderer renderer(ctx(), front.width, front.height);
  for (const engine::RenderCamera* camera : {&front, &back}) {
    const engine::RenderedView view = renderer.render(mesh, *camera);
    size_t covered = 0;
    for (size_t p = 0; p < view.pixel_count(); ++p) {
      if (view.depth[p] == 0) continue;
      ++covered;
      EXPECT_NEAR(view.depth[p], 2.0, 1e-5);
      EXPECT_EQ(view.label[p], 3);
    }
    EXPECT_GT(covered, view.pixel_count() / 4);
  }
}

TEST_F(Renderer, EmptyViewIsAllZeros) {
  const SceneMesh scene = furnished_room();
  const engine::RenderMesh mesh(ctx(), scene.view());
  engine::MeshRenderer renderer(ctx(), 160, 120);
  // Outside the room, looking away from it.
  const engine::RenderCamera away = camera_at(160, 120, {-1.0, 1.5, 1.3}, {-5.0, 1.5, 1.3});
  const engine::RenderedView view = renderer.render(mesh, away);
  EXPECT_EQ(view.width, 160u);
  EXPECT_EQ(view.height, 120u);
  ASSERT_EQ(view.depth.size(), 160u * 120u);
  ASSERT_EQ(view.rgba.size(), 4u * 160u * 120u);
  EXPECT_TRUE(all_zero(view));
  EXPECT_TRUE(all_zero(reference::RayCaster(scene.view()).render(away)));
  // A mesh without triangles renders nothing too, even after a full view.
  const engine::RenderedView full = renderer.render(mesh, room_cameras(160, 120)[0]);
  EXPECT_FALSE(all_zero(full));
  const engine::RenderMesh empty(ctx(), engine::LabelledMeshView{});
  EXPECT_TRUE(all_zero(renderer.render(empty, room_cameras(160, 120)[0])));
}

TEST_F(Renderer, RerenderingGivesIdenticalBytes) {
  const SceneMesh scene = furnished_room();
  const engine::RenderMesh mesh(ctx(), scene.view());
  engine::MeshRenderer renderer(ctx(), 160, 120);
  const auto cameras = room_cameras(160, 120);
  const engine::RenderedView first = renderer.render(mesh, cameras[0]);
  engine::RenderedView other = renderer.render(mesh, cameras[1]);
  renderer.render(mesh, cameras[0], other);  // reuses the storage of another view
  EXPECT_EQ(std::memcmp(first.depth.data(), other.depth.data(), first.depth.size() * sizeof(float)), 0);
  EXPECT_EQ(first.rgba, other.rgba);
  EXPECT_EQ(first.label, other.label);
  EXPECT_EQ(first.instance, other.instance);
  // A second renderer and a second upload give the same bytes as well.
  const engine::RenderMesh mesh2(ctx(), scene.view());
  engine::MeshRenderer renderer2(ctx(), 160, 120);
  const engine::RenderedView again = renderer2.render(mesh2, cameras[0]);
  EXPECT_EQ(std::memcmp(first.depth.data(), again.depth.data(), first.depth.size() * sizeof(float)), 0);
  EXPECT_EQ(first.rgba, again.rgba);
  EXPECT_EQ(first.label, again.label);
}

template <typename Fn>
std::string error_of(Fn&& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST_F(Renderer, RejectsMeshesOverTheDeviceLimits) {
  SceneMesh m;
  m.patch({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 1, 1, 1, 1, {1, 1, 1});  // 4 vertices, 2 triangles
  const engine::RenderMeshLimits device = engine::RenderMeshLimits::of(ctx());
  EXPECT_EQ(device.max_buffer_bytes, ctx().limits().max_buffer_size);
  EXPECT_GE(device.max_index_value, (1u << 24) - 1);

  engine::RenderMeshLimits small = device;
  small.max_buffer_bytes = 40;  // the 48 bytes of positions do not fit
  std::string e = error_of([&] { engine::RenderMesh(ctx(), m.view(), small); });
  EXPECT_NE(e.find("positions of 4 vertices need 48 bytes"), std::string::npos) << e;
  EXPECT_NE(e.find("40 bytes"), std::string::npos) << e;

  small = device;
  small.max_index_value = 2;  // vertex 3 is out of a draw's reach
  e = error_of([&] { engine::RenderMesh(ctx(), m.view(), small); });
  EXPECT_NE(e.find("4 vertices"), std::string::npos) << e;
  EXPECT_NE(e.find("maxDrawIndexedIndexValue"), std::string::npos) << e;

  // Within the limits the same mesh uploads.
  EXPECT_NO_THROW(engine::RenderMesh(ctx(), m.view(), device));
}

TEST_F(Renderer, RejectsBadMeshesAndCameras) {
  SceneMesh m;
  m.patch({0, 0, 2}, {1, 0, 0}, {0, 1, 0}, 1, 1, 1, 1, {1, 1, 1});
  // Both sides reject the same input with the same message.
  auto both = [&](const SceneMesh& bad) {
    const std::string gpu = error_of([&] { engine::RenderMesh(ctx(), bad.view()); });
    const std::string cpu = error_of([&] { reference::RayCaster{bad.view()}; });
    EXPECT_EQ(gpu, cpu);
    return gpu;
  };
  SceneMesh bad = m;
  bad.indices[4] = 9;
  EXPECT_NE(both(bad).find("index 4 (triangle 1) is 9, past the 4 vertices"), std::string::npos);
  bad = m;
  bad.colors.pop_back();
  EXPECT_NE(both(bad).find("11 colour bytes for 4 vertices"), std::string::npos);
  bad = m;
  bad.instances.push_back(0);
  EXPECT_NE(both(bad).find("5 instances for 4 vertices"), std::string::npos);
  bad = m;
  bad.indices.pop_back();
  EXPECT_NE(both(bad).find("5 indices, not 3 per triangle"), std::string::npos);
  bad = m;
  bad.positions[7] = NAN;
  EXPECT_NE(both(bad).find("vertex 2 has a non-finite position"), std::string::npos);

  const engine::RenderMesh mesh(ctx(), m.view());
  engine::MeshRenderer renderer(ctx(), 32, 24);
  engine::RenderCamera camera;
  camera.width = 32;
  camera.height = 24;
  camera.intrinsics = {20.0f, 20.0f, 15.5f, 11.5f};
  EXPECT_NO_THROW(renderer.render(mesh, camera));
  engine::RenderCamera wrong = camera;
  wrong.width = 64;
  EXPECT_NE(error_of([&] { renderer.render(mesh, wrong); }).find("is 64x24 but the renderer was built for 32x24"),
            std::string::npos);
  wrong = camera;
  wrong.near_m = 0.0f;
  EXPECT_NE(error_of([&] { renderer.render(mesh, wrong); }).find("0 < near < far"), std::string::npos);
  wrong = camera;
  wrong.intrinsics.fx = -1.0f;
  EXPECT_NE(error_of([&] { renderer.render(mesh, wrong); }).find("focal lengths"), std::string::npos);
  wrong = camera;
  wrong.camera_to_world(0, 0) = 2.0;
  EXPECT_NE(error_of([&] { renderer.render(mesh, wrong); }).find("not a rotation"), std::string::npos);
  wrong = camera;
  wrong.camera_to_world(3, 0) = 0.5;
  EXPECT_NE(error_of([&] { renderer.render(mesh, wrong); }).find("last row"), std::string::npos);
  EXPECT_NE(error_of([&] { engine::MeshRenderer(ctx(), 0, 24); }).find("image size 0x24"), std::string::npos);
  EXPECT_NE(error_of([&] { engine::MeshRenderer(ctx(), 1u << 20, 24); }).find("outside"), std::string::npos);
}

// A million vertices and two million triangles in a plane facing the
// camera, labelled by quadrant: depth and labels as the geometry says. The
// vertex and index buffers are bound as vertex and index buffers, so their
// bound is maxMemoryAllocationSize (2 GiB on lavapipe, well over 100 million
// vertices), not the 128 MiB of a storage binding. Two million vertices
// pass as well; a million keeps this test near a second on lavapipe, where
// the cost grows with the triangle count.
TEST_F(Renderer, RendersAMeshOfAMillionVertices) {
  const int n = 1001;  // vertices per side
  SceneMesh m;
  const size_t vertices = size_t(n) * n;
  m.positions.resize(3 * vertices);
  m.colors.resize(3 * vertices);
  m.labels.resize(vertices);
  m.instances.assign(vertices, 7);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const size_t k = size_t(j) * n + i;
      const double x = -3.0 + 6.0 * i / (n - 1), y = -2.25 + 4.5 * j / (n - 1);
      m.positions[3 * k] = float(x);
      m.positions[3 * k + 1] = float(y);
      m.positions[3 * k + 2] = 2.0f;
      m.colors[3 * k] = 100;
      m.colors[3 * k + 1] = 150;
      m.colors[3 * k + 2] = 200;
      m.labels[k] = static_cast<uint16_t>(1 + (x > 0) + 2 * (y > 0));
    }
  }
  m.indices.resize(6 * size_t(n - 1) * (n - 1));
  size_t q = 0;
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const uint32_t a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      for (uint32_t index : {a, b, d, a, d, c}) m.indices[q++] = index;
    }
  }
  ASSERT_GE(m.view().vertex_count(), 1000000u);
  engine::RenderCamera camera;
  camera.width = 160;
  camera.height = 120;
  camera.intrinsics = {60.0f, 60.0f, 79.5f, 59.5f};
  const engine::RenderMesh mesh(ctx(), m.view());
  EXPECT_EQ(mesh.vertex_count(), uint32_t(n) * n);
  engine::MeshRenderer renderer(ctx(), camera.width, camera.height);
  const engine::RenderedView view = renderer.render(mesh, camera);
  size_t wrong_depth = 0, wrong_label = 0, wrong_rest = 0;
  for (uint32_t v = 0; v < camera.height; ++v) {
    for (uint32_t u = 0; u < camera.width; ++u) {
      const size_t p = size_t(v) * camera.width + u;
      wrong_depth += std::abs(view.depth[p] - 2.0f) > 1e-4f;
      wrong_rest += view.instance[p] != 7 || view.rgba[4 * p] != 100 || view.rgba[4 * p + 1] != 150 ||
                    view.rgba[4 * p + 2] != 200 || view.rgba[4 * p + 3] != 255;
      const double du = u - camera.intrinsics.cx, dv = v - camera.intrinsics.cy;
      if (std::abs(du) < 1 || std::abs(dv) < 1) continue;  // the quadrant seams
      wrong_label += view.label[p] != 1 + (du > 0) + 2 * (dv > 0);
    }
  }
  EXPECT_EQ(wrong_depth, 0u);
  EXPECT_EQ(wrong_label, 0u);
  EXPECT_EQ(wrong_rest, 0u);
}

}  // namespace
}  // namespace semfuse::test
