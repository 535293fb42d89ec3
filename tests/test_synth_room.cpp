// The procedural rooms behind `semfuse synth`: every ScanNet benchmark class
// appears, every vertex is labelled, and the same seed gives the same room.

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "host/synth/room_generator.h"

namespace semfuse::host::synth {
namespace {

const uint16_t kBenchmarkClasses[20] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39};

TEST(SynthRoom, HoldsEveryBenchmarkClassWithLabelledVertices) {
  for (uint64_t seed : {1u, 2u, 3u, 17u, 123456u}) {
    const SynthRoom room = generate_room(seed);
    const LabelledMesh& m = room.mesh;
    const size_t n = m.mesh.vertex_count();
    ASSERT_GT(n, 10000u);
    ASSERT_EQ(m.labels.size(), n);
    ASSERT_EQ(m.instances.size(), n);
    ASSERT_EQ(m.segments.size(), n);
    ASSERT_EQ(m.mesh.normals.size(), 3 * n);
    ASSERT_EQ(m.mesh.colors.size(), 3 * n);
    std::set<uint16_t> classes;
    for (const auto& o : room.objects) {
      classes.insert(o.nyu40_id);
      const auto cats = raw_categories();
      const auto it = std::find_if(cats.begin(), cats.end(), [&](const RawCategory& c) { return o.raw_category == c.name; });
      ASSERT_NE(it, cats.end()) << o.raw_category << " is not in raw_categories()";
      EXPECT_EQ(it->nyu40_id, o.nyu40_id) << o.raw_category;
    }
    for (uint16_t c : kBenchmarkClasses) EXPECT_TRUE(classes.count(c)) << "class " << c << " missing, seed " << seed;

    // Every vertex belongs to an object whose class it carries, and lies in
    // the room and in that object's bounds.
    for (size_t v = 0; v < n; ++v) {
      const uint16_t inst = m.instances[v];
      ASSERT_GE(inst, 1);
      ASSERT_LE(inst, room.objects.size());
      const SynthObject& o = room.objects[inst - 1];
      ASSERT_EQ(m.labels[v], o.nyu40_id);
      const Eigen::Vector3f p(m.mesh.positions[3 * v], m.mesh.positions[3 * v + 1], m.mesh.positions[3 * v + 2]);
      ASSERT_TRUE(o.bounds.exteriorDistance(p) < 1e-3f) << o.raw_category << " vertex outside its bounds";
      ASSERT_TRUE((p.array() >= -1e-3f).all() && (p.array() <= room.size.array() + 1e-3f).all());
      const Eigen::Vector3f nrm(m.mesh.normals[3 * v], m.mesh.normals[3 * v + 1], m.mesh.normals[3 * v + 2]);
      ASSERT_NEAR(nrm.norm(), 1.0f, 1e-4f);
    }
    for (uint32_t i : m.mesh.indices) ASSERT_LT(i, n);
    // Triangles face their vertices' normals (counter-clockwise from free space).
    for (size_t t = 0; t < m.mesh.triangle_count(); t += 7) {
      const auto at = [&](int k) {
        const uint32_t i = m.mesh.indices[3 * t + k];
        return Eigen::Vector3f(m.mesh.positions[3 * i], m.mesh.positions[3 * i + 1], m.mesh.positions[3 * i + 2]);
      };
      const uint32_t i0 = m.mesh.indices[3 * t];
      const Eigen::Vector3f face = (at(1) - at(0)).cross(at(2) - at(0));
      const Eigen::Vector3f nrm(m.mesh.normals[3 * i0], m.mesh.normals[3 * i0 + 1], m.mesh.normals[3 * i0 + 2]);
      ASSERT_GT(face.dot(nrm), 0.0f) << "triangle " << t << " of " << room.objects[m.instances[i0] - 1].raw_category;
    }
  }
}

TEST(SynthRoom, SameSeedSameRoomOtherSeedOtherRoom) {
  const SynthRoom a = generate_room(42), b = generate_room(42), c = generate_room(43);
  EXPECT_EQ(a.mesh.mesh.positions, b.mesh.mesh.positions);
  EXPECT_EQ(a.mesh.mesh.indices, b.mesh.mesh.indices);
  EXPECT_EQ(a.mesh.labels, b.mesh.labels);
  EXPECT_EQ(a.mesh.mesh.colors, b.mesh.mesh.colors);
  EXPECT_NE(a.mesh.mesh.positions, c.mesh.mesh.positions);
}

TEST(SynthRoom, TallFurnitureKeepsOutOfTheCameraZone) {
  for (uint64_t seed : {5u, 6u, 7u}) {
    const SynthRoom room = generate_room(seed);
    const Eigen::Vector2f c = 0.5f * room.size.head<2>();
    for (const auto& box : room.obstacles) {
      const bool inside_x = box.max().x() > c.x() - 0.3f * room.size.x() && box.min().x() < c.x() + 0.3f * room.size.x();
      const bool inside_y = box.max().y() > c.y() - 0.3f * room.size.y() && box.min().y() < c.y() + 0.3f * room.size.y();
      EXPECT_FALSE(inside_x && inside_y) << "seed " << seed;
    }
  }
}

}  // namespace
}  // namespace semfuse::host::synth
