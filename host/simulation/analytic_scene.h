#pragma once
// Analytic test scenes: a union of simple solids (boxes rotated about z,
// spheres, vertical cylinders, a room shell made of six slabs) whose surface
// is known exactly. The TSDF fusion tests and the benchmark fuse frames
// rendered from these scenes (rgbd_renderer.h) and score the mesh against
// the exact surface with distance_to_surface().
//
// Units are metres, the world is right-handed with z up. Free space is where
// signed_distance() > 0; there it is the exact Euclidean distance to the
// nearest surface. Inside a solid it is negative and exact except within a
// seam where two solids touch (e.g. a cylinder standing on the floor): there
// the touching faces, which are not part of the union's surface, still count,
// so |signed_distance| can be smaller than the true depth below the surface.
//
// Every surface point belongs to one object (object ids start at 1; 0 means
// "nothing"); each object carries a name and an nyu40 class id so semantic
// tests can check labels against the truth.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace semfuse::simulation {

// Albedo in linear [0, 1] RGB with a procedural pattern in world coordinates,
// so the colour is the same from every view.
struct Material {
  enum class Pattern { Plain, Checker, Stripes };
  Eigen::Vector3d color{0.7, 0.7, 0.7};
  Eigen::Vector3d color2{0.4, 0.4, 0.4};  // the checker's / stripes' other colour
  Pattern pattern = Pattern::Plain;
  double period = 0.25;                      // metres per checker cell or stripe
  Eigen::Vector3d stripe_axis{0.0, 0.0, 1.0};  // stripes vary along this (unit) axis

  Eigen::Vector3d albedo_at(const Eigen::Vector3d& p) const;

  static Material plain(Eigen::Vector3d c) { return {c, c, Pattern::Plain, 1.0, {0, 0, 1}}; }
  static Material checker(Eigen::Vector3d a, Eigen::Vector3d b, double period) {
    return {a, b, Pattern::Checker, period, {0, 0, 1}};
  }
  static Material stripes(Eigen::Vector3d a, Eigen::Vector3d b, double period, Eigen::Vector3d axis) {
    return {a, b, Pattern::Stripes, period, axis.normalized()};
  }
};

struct SurfaceHit {
  double t = 0.0;            // distance from the origin along the unit ray direction
  Eigen::Vector3d point;     // world, on the surface
  Eigen::Vector3d normal;    // unit, pointing out of the solid (into free space for a ray from free space)
  Eigen::Vector3d albedo;    // textured albedo at point, [0, 1]
  int object_id = 0;
};

struct ObjectInfo {
  std::string name;
  int nyu40_class = 0;  // 1 wall, 2 floor, 3 cabinet, 7 table, 22 ceiling, 29 box, 39 otherfurniture, 40 otherprop
};

// One primitive of the union. Boxes rotate about the vertical axis through
// their centre; cylinders are vertical and capped.
struct Solid {
  enum class Kind { Box, Sphere, Cylinder };
  Kind kind = Kind::Box;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // box centre, sphere centre, cylinder mid-axis point
  Eigen::Vector3d half = Eigen::Vector3d::Zero();    // box half extents; cylinder (radius, radius, half height)
  double radius = 0.0;                               // sphere and cylinder
  double cos_yaw = 1.0, sin_yaw = 0.0;               // box rotation about z (local -> world)
  double bound_radius = 0.0;                         // bounding sphere about centre, for ray culling
  int object_id = 0;
  Material material;

  double signed_distance(const Eigen::Vector3d& p) const;
  // First crossing of this solid's boundary with t in (t_min, t_max) along a
  // unit direction; fills the outward normal. nullopt if none.
  std::optional<double> crossing(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                 double t_max, Eigen::Vector3d* normal, Eigen::Vector3d* point) const;
  Eigen::AlignedBox3d bounds() const;
};

class AnalyticScene {
 public:
  // Exact Euclidean distance to the surface in free space, negative inside solids.
  double signed_distance(const Eigen::Vector3d& p) const;
  // |signed_distance|: the score of a mesh vertex.
  double distance_to_surface(const Eigen::Vector3d& p) const;
  // Nearest surface crossing with t in (t_min, t_max); dir need not be unit
  // (it is normalised; t is a Euclidean distance).
  std::optional<SurfaceHit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                      double t_min = 1e-9,
                                      double t_max = std::numeric_limits<double>::infinity()) const;
  Eigen::AlignedBox3d bounds() const;

  // The room's free interior when the scene has a room shell.
  const std::optional<Eigen::AlignedBox3d>& room_interior() const { return room_interior_; }
  const std::vector<Solid>& solids() const { return solids_; }
  const std::vector<ObjectInfo>& objects() const { return objects_; }  // objects()[id - 1]
  const ObjectInfo& object(int id) const { return objects_.at(static_cast<size_t>(id - 1)); }

  // A 4 x 5 x 2.6 m room (interior x in [-2, 2], y in [-2.5, 2.5], z in [0, 2.6],
  // 0.2 m thick floor, ceiling and walls) holding a table (top 1.2 x 0.8 at
  // 0.72-0.76 m on four legs), a ball (r 0.35) and a crate on the floor, a
  // vertical cylinder (r 0.25, 1 m) and a tall cabinet turned 25 degrees
  // about z. Everything rests on the floor; no two objects overlap.
  static AnalyticScene box_room();
  static AnalyticScene single_sphere(const Eigen::Vector3d& centre, double radius);
  static std::optional<AnalyticScene> by_name(const std::string& name);  // "box_room", "single_sphere"

  // Builders. object_id 0 creates a new object named `name`; pass an id that
  // add_object() returned to add another part to that object.
  int add_object(const std::string& name, int nyu40_class);
  void add_box(const Eigen::Vector3d& min, const Eigen::Vector3d& max, const Material& m, int object_id);
  void add_rotated_box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extents, double yaw_rad,
                       const Material& m, int object_id);
  void add_sphere(const Eigen::Vector3d& centre, double radius, const Material& m, int object_id);
  void add_vertical_cylinder(const Eigen::Vector3d& base_centre, double radius, double height,
                             const Material& m, int object_id);
  // Six non-overlapping slabs around the interior box; creates the objects
  // "floor" (nyu40 2), "wall" (1) and "ceiling" (22).
  void add_room_shell(const Eigen::AlignedBox3d& interior, double thickness, const Material& floor,
                      const Material& walls, const Material& ceiling);

 private:
  void check_id(int object_id) const;

  std::vector<Solid> solids_;
  std::vector<ObjectInfo> objects_;
  std::optional<Eigen::AlignedBox3d> room_interior_;
};

}  // namespace semfuse::simulation
