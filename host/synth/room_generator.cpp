#include "host/synth/room_generator.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <stdexcept>

#include "host/synth/random.h"

namespace semfuse::host::synth {

using Eigen::AlignedBox2f;
using Eigen::AlignedBox3f;
using Eigen::Isometry3f;
using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

// NYU40 ids of the classes the generator builds.
enum Nyu40 : uint16_t {
  kWall = 1, kFloor = 2, kCabinet = 3, kBed = 4, kChair = 5, kSofa = 6, kTable = 7, kDoor = 8,
  kWindow = 9, kBookshelf = 10, kPicture = 11, kCounter = 12, kDesk = 14, kCurtain = 16,
  kCeiling = 22, kRefrigerator = 24, kShowerCurtain = 28, kToilet = 33, kSink = 34, kBathtub = 36,
  kOtherFurniture = 39,
};

using Rgb = std::array<uint8_t, 3>;

// A wall seen from inside: it starts at `origin` and runs `length` along
// `tangent`; `inward` points into the room. (tangent, inward, up) is a
// right-handed frame, which is the local frame of everything placed on it.
struct Wall {
  Vector3f origin, tangent, inward;
  float length;
};

// An object's local frame against a wall: x along the wall from `s`, y away
// from the wall, z up from the floor.
Isometry3f frame_on_wall(const Wall& w, float s) {
  Isometry3f pose = Isometry3f::Identity();
  pose.linear().col(0) = w.tangent;
  pose.linear().col(1) = w.inward;
  pose.linear().col(2) = Vector3f::UnitZ();
  pose.translation() = w.origin + s * w.tangent;
  return pose;
}

Isometry3f frame_at(const Vector2f& xy, float yaw) {
  Isometry3f pose = Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(yaw, Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Vector3f(xy.x(), xy.y(), 0.0f);
  return pose;
}

// World bounds of the local box [lo, hi] under `pose`.
AlignedBox3f world_box(const Isometry3f& pose, const Vector3f& lo, const Vector3f& hi) {
  AlignedBox3f box;
  for (int corner = 0; corner < 8; ++corner) {
    const Vector3f p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(), (corner & 4) ? hi.z() : lo.z());
    box.extend(pose * p);
  }
  return box;
}

Rgb vary(Random& rng, Rgb base, int spread) {
  for (auto& c : base) c = static_cast<uint8_t>(std::clamp(int(c) + rng.integer(-spread, spread), 0, 255));
  return base;
}

class RoomLayout {
 public:
  RoomLayout(const Vector3f& size, Random& rng, float max_edge) : size_(size), rng_(rng), builder_(max_edge) {
    const float L = size.x(), W = size.y();
    walls_ = {Wall{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, L}, Wall{{L, 0, 0}, {0, 1, 0}, {-1, 0, 0}, W},
              Wall{{L, W, 0}, {-1, 0, 0}, {0, -1, 0}, L}, Wall{{0, W, 0}, {0, -1, 0}, {1, 0, 0}, W}};
    // The camera's path stays around the middle; nothing tall may stand there.
    const Vector2f c(0.5f * L, 0.5f * W);
    camera_zone_ = AlignedBox2f(c - Vector2f(0.3f * L, 0.3f * W), c + Vector2f(0.3f * L, 0.3f * W));
  }

  SynthRoom& room() { return room_; }

  void build_shell() {
    const float L = size_.x(), W = size_.y(), H = size_.z();
    const PartInfo floor = part(begin_object(kFloor, "floor", AlignedBox3f(Vector3f(0, 0, 0), Vector3f(L, W, 0)),
                                             Texture::kGrain, 0.15f),
                                vary(rng_, {150, 110, 75}, 25));
    builder_.add_grid(floor, {0, 0, 0}, {L, 0, 0}, {0, W, 0});
    const PartInfo ceiling = part(begin_object(kCeiling, "ceiling",
                                               AlignedBox3f(Vector3f(0, 0, H), Vector3f(L, W, H)), Texture::kPlain),
                                  vary(rng_, {235, 235, 230}, 8));
    builder_.add_grid(ceiling, {0, 0, H}, {0, W, 0}, {L, 0, 0});
    const Rgb wall_colour = vary(rng_, {215, 210, 195}, 20);
    for (const Wall& w : walls_) {
      const AlignedBox3f bounds(w.origin.cwiseMin(w.origin + w.length * w.tangent),
                                (w.origin + w.length * w.tangent).cwiseMax(w.origin) + Vector3f(0, 0, H));
      const PartInfo p = part(begin_object(kWall, "wall", bounds, Texture::kSpeckle, 0.05f), vary(rng_, wall_colour, 6));
      builder_.add_grid(p, w.origin, H * Vector3f::UnitZ(), w.length * w.tangent);
    }
  }

  // Finds a free spot of width x depth against some wall (tall objects also
  // keep out of the camera's zone); `reserve_depth` keeps floor in front
  // free too (a door's swing). Returns the local frame.
  std::optional<Isometry3f> place_on_wall(float width, float depth, float height, float reserve_depth = 0.0f,
                                          int wall = -1) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const int w = wall >= 0 ? wall : rng_.integer(0, 3);
      const Wall& wl = walls_[w];
      if (wl.length < width + 0.1f) continue;
      const float s = rng_.uniform(0.05f, wl.length - width - 0.05f);
      const Isometry3f pose = frame_on_wall(wl, s);
      const AlignedBox3f box = world_box(pose, {0, 0, 0}, {width, std::max(depth, reserve_depth), height});
      if (!floor_is_free(box, height > kTallHeight)) continue;
      if (blocks_high_item(w, s, s + width, height)) continue;
      floor_boxes_.push_back(box);
      wall_items_.push_back({w, s, s + width, 0.0f, height});
      return pose;
    }
    return std::nullopt;
  }

  // A spot on a wall for an item from z0 to z1 that stands on nothing
  // (pictures, windows): clear of floor items taller than z0.
  std::optional<Isometry3f> place_high_on_wall(float width, float z0, float z1) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const int w = rng_.integer(0, 3);
      const Wall& wl = walls_[w];
      if (wl.length < width + 0.4f) continue;
      const float s = rng_.uniform(0.2f, wl.length - width - 0.2f);
      bool clear = true;
      for (const WallItem& it : wall_items_) {
        const bool overlaps = it.wall == w && s < it.b + 0.1f && s + width > it.a - 0.1f;
        if (overlaps && it.z1 > z0 - 0.05f && it.z0 < z1 + 0.05f) clear = false;
      }
      if (!clear) continue;
      wall_items_.push_back({w, s, s + width, z0, z1});
      return frame_on_wall(wl, s);
    }
    return std::nullopt;
  }

  // A free-standing spot (tables, chairs) for a footprint of radius r.
  bool floor_is_free(const AlignedBox3f& box, bool tall) const {
    const AlignedBox2f foot(box.min().head<2>(), box.max().head<2>());
    if (foot.min().x() < -1e-3f || foot.min().y() < -1e-3f || foot.max().x() > size_.x() + 1e-3f ||
        foot.max().y() > size_.y() + 1e-3f) {
      return false;
    }
    if (tall && camera_zone_.intersects(foot)) return false;
    for (const AlignedBox3f& other : floor_boxes_) {
      const AlignedBox2f o(other.min().head<2>() - Vector2f(0.05f, 0.05f), other.max().head<2>() + Vector2f(0.05f, 0.05f));
      if (o.intersects(foot)) return false;
    }
    return true;
  }
  void occupy(const AlignedBox3f& box) { floor_boxes_.push_back(box); }

  // Starts a new object; returns its instance id (object id + 1).
  uint16_t begin_object(uint16_t nyu40, std::string raw, const AlignedBox3f& bounds, Texture texture,
                        float scale = 0.1f) {
    SynthObject o;
    o.object_id = static_cast<uint32_t>(room_.objects.size());
    o.nyu40_id = nyu40;
    o.raw_category = std::move(raw);
    o.bounds = bounds;
    o.texture = texture;
    o.texture_scale = scale;
    room_.objects.push_back(o);
    if (bounds.max().z() > kTallHeight && nyu40 != kWall && nyu40 != kFloor && nyu40 != kCeiling) {
      room_.obstacles.push_back(bounds);
    }
    return static_cast<uint16_t>(o.object_id + 1);
  }
  PartInfo part(uint16_t instance, Rgb albedo) const {
    PartInfo p;
    p.instance = instance;
    p.label = room_.objects[instance - 1].nyu40_id;
    p.albedo = albedo;
    return p;
  }
  MeshBuilder& builder() { return builder_; }
  Random& rng() { return rng_; }
  const Vector3f& size() const { return size_; }
  void finish() { room_.mesh = builder_.take(); room_.size = size_; }

  static constexpr float kTallHeight = 1.1f;

 private:
  bool blocks_high_item(int wall, float a, float b, float height) const {
    for (const WallItem& it : wall_items_) {
      const bool overlaps = it.wall == wall && a < it.b + 0.1f && b > it.a - 0.1f;
      if (overlaps && it.z0 > 0.0f && height > it.z0 - 0.05f) return true;
    }
    return false;
  }

  struct WallItem {
    int wall;
    float a, b;    // span along the wall
    float z0, z1;  // height range (z0 = 0 for floor items)
  };

  Vector3f size_;
  Random& rng_;
  MeshBuilder builder_;
  std::array<Wall, 4> walls_;
  AlignedBox2f camera_zone_;
  std::vector<AlignedBox3f> floor_boxes_;
  std::vector<WallItem> wall_items_;
  SynthRoom room_;
};

constexpr uint32_t kNotBack = kAllFaces & ~kFaceMinusY;                // against the wall
constexpr uint32_t kNotBackOrBottom = kAllFaces & ~(kFaceMinusY | kFaceMinusZ);
constexpr uint32_t kNotBottom = kAllFaces & ~kFaceMinusZ;              // on the floor

// Four legs under a top spanning [x0, x1] x [y0, y1], of side t, to height h.
void add_legs(MeshBuilder& b, const PartInfo& p, const Isometry3f& pose, float x0, float x1, float y0, float y1,
              float t, float h) {
  for (const float x : {x0, x1 - t}) {
    for (const float y : {y0, y1 - t}) b.add_box(p, pose, {x, y, 0}, {x + t, y + t, h}, kNotBottom);
  }
}

// A chair in its own frame: seat centred on the origin, backrest at -y, so
// it faces +y.
void build_chair(RoomLayout& r, const Isometry3f& pose) {
  Random& rng = r.rng();
  const float half = rng.uniform(0.2f, 0.25f), seat = rng.uniform(0.42f, 0.48f), back = seat + rng.uniform(0.35f, 0.5f);
  const uint16_t id = r.begin_object(kChair, rng.chance(0.5) ? "chair" : "office chair",
                                     world_box(pose, {-half, -half, 0}, {half, half, back}), Texture::kGrain, 0.04f);
  const PartInfo p = r.part(id, vary(rng, rng.chance(0.5) ? Rgb{120, 80, 50} : Rgb{60, 60, 70}, 20));
  MeshBuilder& b = r.builder();
  b.add_box(p, pose, {-half, -half, seat - 0.05f}, {half, half, seat});
  add_legs(b, p, pose, -half, half, -half, half, 0.04f, seat - 0.05f);
  b.add_box(p, pose, {-half, -half, seat}, {half, -half + 0.05f, back}, kNotBottom);
}

void build_table_with_chairs(RoomLayout& r) {
  Random& rng = r.rng();
  const Vector3f room = r.size();
  const float w = rng.uniform(1.2f, 1.6f), d = rng.uniform(0.8f, 0.9f), h = rng.uniform(0.72f, 0.76f);
  for (int attempt = 0; attempt < 200; ++attempt) {
    const Vector2f c(room.x() * rng.uniform(0.35f, 0.65f), room.y() * rng.uniform(0.35f, 0.65f));
    const Isometry3f pose = frame_at(c, rng.chance(0.5) ? 0.0f : 1.5707963f);
    // Chairs pulled out on the long sides need 0.6 m beyond the table.
    const AlignedBox3f reach = world_box(pose, {-w / 2, -d / 2 - 0.65f, 0}, {w / 2, d / 2 + 0.65f, h});
    if (!r.floor_is_free(reach, false)) continue;
    r.occupy(reach);
    const uint16_t id = r.begin_object(kTable, rng.chance(0.5) ? "table" : "dining table",
                                       world_box(pose, {-w / 2, -d / 2, 0}, {w / 2, d / 2, h}), Texture::kGrain, 0.08f);
    const PartInfo p = r.part(id, vary(rng, {140, 95, 60}, 25));
    r.builder().add_box(p, pose, {-w / 2, -d / 2, h - 0.04f}, {w / 2, d / 2, h});
    add_legs(r.builder(), p, pose, -w / 2 + 0.03f, w / 2 - 0.03f, -d / 2 + 0.03f, d / 2 - 0.03f, 0.05f, h - 0.04f);
    const int chairs = rng.integer(2, 4);
    for (int k = 0; k < chairs; ++k) {
      const float side = (k % 2 == 0) ? -1.0f : 1.0f;
      const float along = (chairs > 2 ? (k < 2 ? -0.25f : 0.25f) : 0.0f) * w;
      // Facing the table: the chair's +y points at the table's centre line.
      const Vector3f at = pose * Vector3f(along, side * (d / 2 + 0.3f), 0.0f);
      const float yaw = std::atan2(pose.linear()(1, 1), pose.linear()(0, 1)) - 1.5707963f +
                        (side > 0 ? 3.14159265f : 0.0f) + static_cast<float>(rng.uniform(-0.25, 0.25));
      build_chair(r, frame_at(at.head<2>(), yaw));
    }
    return;
  }
  throw std::runtime_error("synthetic room: no space for the table");
}

using WallBuilder = std::function<void(RoomLayout&, const Isometry3f&, float w, float d, float h)>;

struct WallPiece {
  float w_min, w_max, d_min, d_max, h_min, h_max;
  float reserve;  // free floor in front (door swing, chair at a desk)
  WallBuilder build;
};

std::vector<WallPiece> wall_pieces() {
  std::vector<WallPiece> pieces;
  // Bed: headboard against the wall, frame, mattress, pillows (part of the bed).
  pieces.push_back({1.4f, 1.8f, 2.0f, 2.1f, 0.9f, 1.1f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kBed, "bed", world_box(pose, {0, 0, 0}, {w, d, h}), Texture::kStripes, 0.12f);
    MeshBuilder& b = r.builder();
    const PartInfo wood = r.part(id, vary(rng, {110, 75, 50}, 20));
    const PartInfo sheet = r.part(id, vary(rng, {200, 190, 220}, 30));
    b.add_box(wood, pose, {0, 0, 0}, {w, 0.06f, h}, kNotBackOrBottom);
    b.add_box(wood, pose, {0, 0.06f, 0}, {w, d, 0.3f}, kAllFaces & ~(kFaceMinusZ | kFaceMinusY));
    b.add_box(sheet, pose, {0.03f, 0.08f, 0.3f}, {w - 0.03f, d - 0.03f, 0.52f}, kNotBottom);
    for (const float x : {0.1f, w / 2 + 0.05f}) b.add_box(sheet, pose, {x, 0.12f, 0.52f}, {x + w / 2 - 0.15f, 0.5f, 0.64f}, kNotBottom);
  }});
  pieces.push_back({0.6f, 1.2f, 0.45f, 0.6f, 0.7f, 1.0f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kCabinet, "cabinet", world_box(pose, {0, 0, 0}, {w, d + 0.02f, h}), Texture::kGrain, 0.06f);
    const PartInfo p = r.part(id, vary(rng, {170, 140, 100}, 30));
    r.builder().add_box(p, pose, {0, 0, 0}, {w, d, h}, kNotBackOrBottom);
    r.builder().add_box(p, pose, {w / 2 - 0.1f, d, h - 0.12f}, {w / 2 + 0.1f, d + 0.02f, h - 0.09f}, kNotBack);
  }});
  pieces.push_back({1.8f, 2.2f, 0.85f, 0.95f, 0.78f, 0.85f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kSofa, rng.chance(0.5) ? "couch" : "sofa", world_box(pose, {0, 0, 0}, {w, d, h}),
                                       Texture::kSpeckle, 0.02f);
    const PartInfo p = r.part(id, vary(rng, {90, 110, 140}, 40));
    MeshBuilder& b = r.builder();
    b.add_box(p, pose, {0, 0, 0}, {w, d, 0.42f}, kNotBackOrBottom);
    b.add_box(p, pose, {0, 0, 0.42f}, {w, 0.22f, h}, kNotBackOrBottom);
    b.add_box(p, pose, {0, 0.22f, 0.42f}, {0.18f, d, 0.62f}, kNotBottom);
    b.add_box(p, pose, {w - 0.18f, 0.22f, 0.42f}, {w, d, 0.62f}, kNotBottom);
  }});
  pieces.push_back({0.8f, 1.0f, 0.3f, 0.4f, 1.6f, 2.0f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kBookshelf, "bookshelf", world_box(pose, {0, 0, 0}, {w, d, h}), Texture::kGrain, 0.05f);
    const PartInfo p = r.part(id, vary(rng, {150, 110, 70}, 30));
    MeshBuilder& b = r.builder();
    const float t = 0.02f;
    b.add_box(p, pose, {t, 0, 0}, {w - t, t, h}, kFacePlusY);
    b.add_box(p, pose, {0, 0, 0}, {t, d, h}, kNotBackOrBottom);
    b.add_box(p, pose, {w - t, 0, 0}, {w, d, h}, kNotBackOrBottom);
    b.add_box(p, pose, {t, 0, h - t}, {w - t, d, h}, kAllFaces & ~(kFaceMinusY | kFaceMinusX | kFacePlusX));
    b.add_box(p, pose, {t, t, 0}, {w - t, d, 0.06f}, kFacePlusZ | kFacePlusY);
    const int shelves = rng.integer(3, 4);
    for (int k = 1; k <= shelves; ++k) {
      const float z = 0.06f + (h - 0.08f) * k / (shelves + 1);
      b.add_box(p, pose, {t, t, z}, {w - t, d, z + t}, kFacePlusZ | kFaceMinusZ | kFacePlusY);
    }
  }});
  pieces.push_back({1.5f, 2.4f, 0.6f, 0.65f, 0.88f, 0.92f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kCounter, rng.chance(0.5) ? "counter" : "kitchen counter",
                                       world_box(pose, {0, 0, 0}, {w, d, h}), Texture::kSpeckle, 0.03f);
    r.builder().add_box(r.part(id, vary(rng, {230, 230, 225}, 15)), pose, {0, 0, 0}, {w, d - 0.03f, h - 0.04f}, kNotBackOrBottom);
    r.builder().add_box(r.part(id, vary(rng, {80, 80, 85}, 20)), pose, {0, 0, h - 0.04f}, {w, d, h}, kNotBack);
  }});
  pieces.push_back({1.1f, 1.5f, 0.6f, 0.75f, 0.72f, 0.76f, 0.75f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kDesk, "desk", world_box(pose, {0, 0, 0}, {w, d, h}), Texture::kGrain, 0.07f);
    const PartInfo p = r.part(id, vary(rng, {185, 160, 120}, 30));
    MeshBuilder& b = r.builder();
    b.add_box(p, pose, {0, 0, h - 0.04f}, {w, d, h}, kNotBack);
    b.add_box(p, pose, {0, 0, 0}, {0.03f, d, h - 0.04f}, kNotBackOrBottom);
    b.add_box(p, pose, {w - 0.03f, 0, 0}, {w, d, h - 0.04f}, kNotBackOrBottom);
    b.add_box(p, pose, {0.03f, 0, 0.3f}, {w - 0.03f, 0.02f, h - 0.04f}, kFacePlusY | kFaceMinusZ);
    // Its chair, in the reserved space in front, facing the desk.
    Isometry3f chair = pose * Eigen::Translation3f(w / 2, d + 0.3f, 0.0f) * Eigen::AngleAxisf(3.14159265f, Vector3f::UnitZ());
    build_chair(r, chair);
  }});
  pieces.push_back({0.6f, 0.75f, 0.65f, 0.75f, 1.7f, 1.9f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kRefrigerator, "refrigerator", world_box(pose, {0, 0, 0}, {w, d + 0.04f, h}), Texture::kPlain);
    const PartInfo p = r.part(id, vary(rng, {235, 235, 238}, 10));
    r.builder().add_box(p, pose, {0, 0, 0}, {w, d, h}, kNotBackOrBottom);
    r.builder().add_box(p, pose, {w - 0.08f, d, 0.9f}, {w - 0.05f, d + 0.04f, 1.4f}, kNotBack);
  }});
  pieces.push_back({0.45f, 0.5f, 0.68f, 0.72f, 0.72f, 0.78f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kToilet, "toilet", world_box(pose, {0, 0, 0}, {w, d, h}), Texture::kPlain);
    const PartInfo p = r.part(id, vary(rng, {245, 245, 245}, 6));
    MeshBuilder& b = r.builder();
    b.add_box(p, pose, {0.02f, 0, 0.4f}, {w - 0.02f, 0.18f, h}, kNotBackOrBottom);
    b.add_cylinder(p, pose, {w / 2, d - 0.22f}, 0.19f, 0.0f, 0.4f);
    b.add_box(p, pose, {w / 2 - 0.1f, 0.15f, 0.0f}, {w / 2 + 0.1f, d - 0.3f, 0.38f}, kNotBottom);
  }});
  pieces.push_back({0.5f, 0.6f, 0.42f, 0.48f, 0.86f, 0.9f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kSink, "sink", world_box(pose, {0, 0, 0}, {w, d, h + 0.15f}), Texture::kPlain);
    const PartInfo p = r.part(id, vary(rng, {240, 240, 240}, 8));
    MeshBuilder& b = r.builder();
    b.add_cylinder(p, pose, {w / 2, 0.18f}, 0.08f, 0.0f, h - 0.18f);
    b.add_box(p, pose, {0, 0, h - 0.18f}, {w, d, h}, kNotBack);
    b.add_cylinder(p, pose, {w / 2, 0.06f}, 0.015f, h, h + 0.15f);  // the tap
  }});
  pieces.push_back({1.5f, 1.7f, 0.7f, 0.8f, 0.52f, 0.58f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t tub = r.begin_object(kBathtub, "bathtub", world_box(pose, {0, 0, 0}, {w, d, h}), Texture::kPlain);
    const PartInfo p = r.part(tub, vary(rng, {240, 240, 245}, 8));
    MeshBuilder& b = r.builder();
    const float t = 0.07f;
    b.add_box(p, pose, {0, 0, 0}, {w, t, h}, kNotBackOrBottom);
    b.add_box(p, pose, {0, d - t, 0}, {w, d, h}, kNotBottom);
    b.add_box(p, pose, {0, t, 0}, {t, d - t, h}, kFacePlusX | kFacePlusZ | kFaceMinusX);
    b.add_box(p, pose, {w - t, t, 0}, {w, d - t, h}, kFaceMinusX | kFacePlusZ | kFacePlusX);
    b.add_box(p, pose, {t, t, 0}, {w - t, d - t, 0.08f}, kFacePlusZ);
    // Its shower curtain hangs along the open side, half drawn.
    const float cw = w * static_cast<float>(rng.uniform(0.4, 0.7));
    const Isometry3f at = pose * Eigen::Translation3f(0.0f, d - 0.04f, 0.0f);
    const uint16_t curtain = r.begin_object(kShowerCurtain, "shower curtain",
                                            world_box(at, {0, -0.05f, 0.6f}, {cw, 0.05f, 2.0f}), Texture::kStripes, 0.05f);
    b.add_folded_sheet(r.part(curtain, vary(rng, {200, 220, 235}, 25)), at, cw, 0.6f, 2.0f, 0.03f, rng.integer(5, 8));
  }});
  pieces.push_back({0.5f, 0.8f, 0.4f, 0.5f, 0.5f, 1.05f, 0.0f, [](RoomLayout& r, const Isometry3f& pose, float w, float d, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kOtherFurniture, rng.chance(0.5) ? "stand" : "furniture",
                                       world_box(pose, {0, 0, 0}, {w, d, h}), Texture::kGrain, 0.05f);
    const PartInfo p = r.part(id, vary(rng, {130, 100, 80}, 30));
    r.builder().add_box(p, pose, {0, 0, h - 0.04f}, {w, d, h}, kNotBack);
    add_legs(r.builder(), p, pose, 0, w, 0, d, 0.04f, h - 0.04f);
  }});
  // Door: a slab 3 cm proud of the wall with a handle; its swing stays free.
  pieces.push_back({0.8f, 0.95f, 0.05f, 0.05f, 2.0f, 2.1f, 0.9f, [](RoomLayout& r, const Isometry3f& pose, float w, float, float h) {
    Random& rng = r.rng();
    const uint16_t id = r.begin_object(kDoor, "door", world_box(pose, {0, 0, 0}, {w, 0.07f, h}), Texture::kGrain, 0.1f);
    const PartInfo p = r.part(id, vary(rng, {160, 120, 85}, 30));
    r.builder().add_box(p, pose, {0, 0, 0}, {w, 0.03f, h}, kNotBackOrBottom);
    r.builder().add_box(p, pose, {w - 0.15f, 0.03f, 0.98f}, {w - 0.05f, 0.07f, 1.02f}, kNotBack);
  }});
  return pieces;
}

void build_window_with_curtains(RoomLayout& r) {
  Random& rng = r.rng();
  const float H = r.size().z();
  const float w = rng.uniform(1.0f, 1.5f), z0 = rng.uniform(0.85f, 1.0f), z1 = std::min(z0 + rng.uniform(1.0f, 1.3f), H - 0.25f);
  const float panel = rng.uniform(0.45f, 0.6f);
  // The curtains hang beside the window down to the floor, so the whole span
  // is a floor item; the window itself sits between them.
  const auto pose = r.place_on_wall(w + 2 * panel, 0.2f, H - 0.05f);
  if (!pose) throw std::runtime_error("synthetic room: no wall space for a window");
  const Isometry3f window = *pose * Eigen::Translation3f(panel, 0.0f, 0.0f);
  const uint16_t id = r.begin_object(kWindow, "window", world_box(window, {0, 0, z0}, {w, 0.05f, z1}), Texture::kPlain);
  MeshBuilder& b = r.builder();
  const PartInfo frame = r.part(id, vary(rng, {245, 245, 245}, 5));
  const PartInfo glass = r.part(id, vary(rng, {150, 180, 200}, 20));
  const float t = 0.05f;
  b.add_box(frame, window, {0, 0, z0}, {w, t, z0 + t}, kNotBack);
  b.add_box(frame, window, {0, 0, z1 - t}, {w, t, z1}, kNotBack);
  b.add_box(frame, window, {0, 0, z0 + t}, {t, t, z1 - t}, kFacePlusY | kFacePlusX | kFaceMinusX);
  b.add_box(frame, window, {w - t, 0, z0 + t}, {w, t, z1 - t}, kFacePlusY | kFacePlusX | kFaceMinusX);
  b.add_grid(glass, window * Vector3f(t, 0.02f, z0 + t), window.linear() * Vector3f(0, 0, z1 - z0 - 2 * t),
             window.linear() * Vector3f(w - 2 * t, 0, 0));
  for (const float x : {0.0f, panel + w}) {
    const Isometry3f at = *pose * Eigen::Translation3f(x, 0.12f, 0.0f);
    const uint16_t c = r.begin_object(kCurtain, "curtain", world_box(at, {0, -0.05f, 0.05f}, {panel, 0.05f, H - 0.05f}),
                                      Texture::kStripes, 0.08f);
    b.add_folded_sheet(r.part(c, vary(rng, {170, 60, 60}, 50)), at, panel, 0.05f, H - 0.05f, 0.04f, rng.integer(3, 5));
  }
}

void build_picture(RoomLayout& r) {
  Random& rng = r.rng();
  const float w = rng.uniform(0.4f, 0.9f), h = rng.uniform(0.3f, 0.7f), zc = rng.uniform(1.4f, 1.7f);
  const auto pose = r.place_high_on_wall(w, zc - h / 2, zc + h / 2);
  if (!pose) return;  // pictures are optional once one exists
  const uint16_t id = r.begin_object(kPicture, "picture", world_box(*pose, {0, 0, zc - h / 2}, {w, 0.025f, zc + h / 2}),
                                     Texture::kChecker, static_cast<float>(rng.uniform(0.05, 0.15)));
  r.builder().add_box(r.part(id, {static_cast<uint8_t>(rng.integer(40, 230)), static_cast<uint8_t>(rng.integer(40, 230)),
                                  static_cast<uint8_t>(rng.integer(40, 230))}),
                      *pose, {0, 0, zc - h / 2}, {w, 0.025f, zc + h / 2}, kNotBack);
}

std::optional<SynthRoom> try_layout(const Vector3f& size, Random rng, float max_edge) {
  RoomLayout r(size, rng, max_edge);
  r.build_shell();
  // Pieces against the walls, largest first so they find space.
  for (const WallPiece& piece : wall_pieces()) {
    const float w = rng.uniform(piece.w_min, piece.w_max), d = rng.uniform(piece.d_min, piece.d_max);
    const float h = rng.uniform(piece.h_min, piece.h_max);
    const auto pose = r.place_on_wall(w, d, h, d + piece.reserve);
    if (!pose) return std::nullopt;
    piece.build(r, *pose, w, d, h);
  }
  try {
    build_window_with_curtains(r);
    if (rng.chance(0.5)) build_window_with_curtains(r);
    build_table_with_chairs(r);
  } catch (const std::runtime_error&) {
    return std::nullopt;
  }
  const int pictures = rng.integer(1, 3);
  for (int k = 0; k < pictures; ++k) build_picture(r);
  bool has_picture = false;
  for (const auto& o : r.room().objects) has_picture = has_picture || o.nyu40_id == kPicture;
  if (!has_picture) return std::nullopt;
  r.finish();
  return std::move(r.room());
}

}  // namespace

std::span<const RawCategory> raw_categories() {
  static const RawCategory kCategories[] = {
      {"wall", kWall}, {"floor", kFloor}, {"cabinet", kCabinet}, {"bed", kBed}, {"chair", kChair},
      {"office chair", kChair}, {"sofa", kSofa}, {"couch", kSofa}, {"table", kTable}, {"dining table", kTable},
      {"door", kDoor}, {"window", kWindow}, {"bookshelf", kBookshelf}, {"picture", kPicture},
      {"counter", kCounter}, {"kitchen counter", kCounter}, {"desk", kDesk}, {"curtain", kCurtain},
      {"ceiling", kCeiling}, {"refrigerator", kRefrigerator}, {"shower curtain", kShowerCurtain},
      {"toilet", kToilet}, {"sink", kSink}, {"bathtub", kBathtub}, {"stand", kOtherFurniture},
      {"furniture", kOtherFurniture},
  };
  return kCategories;
}

SynthRoom generate_room(uint64_t seed, const RoomOptions& options) {
  Random rng(seed);
  Vector3f size(rng.uniform(5.5f, 7.0f), rng.uniform(4.5f, 5.5f), rng.uniform(2.6f, 3.0f));
  for (int attempt = 0; attempt < 20; ++attempt) {
    if (auto room = try_layout(size, rng.fork(attempt), options.max_edge)) return std::move(*room);
    if (attempt % 4 == 3) size += Vector3f(0.5f, 0.5f, 0.0f);  // crowded: a bigger room
  }
  throw std::runtime_error("synthetic room: could not place every object (seed " + std::to_string(seed) + ")");
}

}  // namespace semfuse::host::synth
