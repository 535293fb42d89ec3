#pragma once
// Procedural indoor rooms for synthetic ScanNet-style scans: walls, floor
// and ceiling, a door, windows with curtains, pictures, and furniture of all
// 20 ScanNet benchmark classes built from boxes, cylinders and folded
// sheets. Every object is one instance; the result is the scan's exact,
// labelled ground-truth mesh. Same seed, same room.

#include <Eigen/Geometry>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "host/synth/labelled_mesh.h"

namespace semfuse::host::synth {

// How a surface's colour varies over it (applied per pixel when rendering).
enum class Texture : uint8_t { kPlain, kStripes, kChecker, kGrain, kSpeckle };

struct SynthObject {
  uint32_t object_id = 0;     // ScanNet objectId (0-based); the vertices' instance is object_id + 1
  uint16_t nyu40_id = 0;      // class
  std::string raw_category;   // the name ScanNet's aggregation.json would carry, e.g. "office chair"
  Eigen::AlignedBox3f bounds; // world-space bounding box
  Texture texture = Texture::kPlain;
  float texture_scale = 0.1f; // metres per stripe/check/grain period
};

struct SynthRoom {
  Eigen::Vector3f size;       // interior: x in [0, size.x], y in [0, size.y], z up from the floor at 0
  LabelledMesh mesh;
  std::vector<SynthObject> objects;  // indexed by object_id
  // Boxes the camera must stay out of (tall furniture, walls' neighbourhood
  // is handled by the trajectory itself).
  std::vector<Eigen::AlignedBox3f> obstacles;
};

struct RoomOptions {
  float max_edge = 0.04f;  // longest ground-truth triangle edge, metres
};

// The raw category names objects carry, with their NYU40 class; a scan's
// label map gives them ScanNet label ids 1, 2, ... in this order, the same
// for every seed.
struct RawCategory {
  const char* name;
  uint16_t nyu40_id;
};
std::span<const RawCategory> raw_categories();

// Throws std::runtime_error if no layout fits after enlarging the room a few
// times (it always fits in practice; the check keeps a bug from looping).
SynthRoom generate_room(uint64_t seed, const RoomOptions& options = {});

}  // namespace semfuse::host::synth
