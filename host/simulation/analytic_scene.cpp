#include "host/simulation/analytic_scene.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace semfuse::simulation {

using Eigen::Vector3d;

Vector3d Material::albedo_at(const Vector3d& p) const {
  // The pattern's cell borders are shifted off round coordinates so that a
  // face lying on a multiple of the period does not flicker between colours.
  const double shift = 0.5 * period + 0.0131;
  switch (pattern) {
    case Pattern::Plain:
      return color;
    case Pattern::Checker: {
      long s = 0;
      for (int i = 0; i < 3; ++i) s += static_cast<long>(std::floor((p[i] + shift) / period));
      return (s & 1) ? color2 : color;
    }
    case Pattern::Stripes: {
      const long s = static_cast<long>(std::floor((p.dot(stripe_axis) + shift) / period));
      return (s & 1) ? color2 : color;
    }
  }
  return color;
}

namespace {

// Roots of a t^2 + 2 b t + c = 0, in increasing order, without cancellation.
bool solve_quadratic(double a, double b, double c, double* t0, double* t1) {
  const double disc = b * b - a * c;
  if (disc < 0.0 || a == 0.0) return false;
  const double q = -(b + std::copysign(std::sqrt(disc), b));
  if (q == 0.0) {
    *t0 = *t1 = 0.0;
    return true;
  }
  double r0 = q / a, r1 = c / q;
  if (r0 > r1) std::swap(r0, r1);
  *t0 = r0;
  *t1 = r1;
  return true;
}

Vector3d to_local(const Solid& s, const Vector3d& v) {  // rotation only
  if (s.sin_yaw == 0.0 && s.cos_yaw == 1.0) return v;
  return {s.cos_yaw * v.x() + s.sin_yaw * v.y(), -s.sin_yaw * v.x() + s.cos_yaw * v.y(), v.z()};
}

Vector3d to_world(const Solid& s, const Vector3d& v) {
  if (s.sin_yaw == 0.0 && s.cos_yaw == 1.0) return v;
  return {s.cos_yaw * v.x() - s.sin_yaw * v.y(), s.sin_yaw * v.x() + s.cos_yaw * v.y(), v.z()};
}

}  // namespace

double Solid::signed_distance(const Vector3d& p) const {
  switch (kind) {
    case Kind::Box: {
      const Vector3d q = to_local(*this, p - centre).cwiseAbs() - half;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case Kind::Sphere:
      return (p - centre).norm() - radius;
    case Kind::Cylinder: {
      const Vector3d l = p - centre;
      const double dr = std::hypot(l.x(), l.y()) - radius;
      const double dz = std::abs(l.z()) - half.z();
      return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0)) + std::min(std::max(dr, dz), 0.0);
    }
  }
  return std::numeric_limits<double>::infinity();
}

namespace {

// One body for the lean first pass (t only, kDetails false) and the winner's
// second pass, so both do the same arithmetic and return the same t.
template <bool kDetails>
inline bool crossing_impl(const Solid& s, const Vector3d& o, const Vector3d& d, double t_min, double t_max,
                          double* t_out, Vector3d* normal, Vector3d* point) {
  switch (s.kind) {
    case Solid::Kind::Box: {
      const Vector3d lo = to_local(s, o - s.centre);
      const Vector3d ld = to_local(s, d);
      double t_near = -std::numeric_limits<double>::infinity();
      double t_far = std::numeric_limits<double>::infinity();
      int axis_near = -1, axis_far = -1;
      for (int i = 0; i < 3; ++i) {
        if (ld[i] == 0.0) {
          if (lo[i] < -s.half[i] || lo[i] > s.half[i]) return false;
          continue;
        }
        const double inv = 1.0 / ld[i];
        double t1 = (-s.half[i] - lo[i]) * inv;
        double t2 = (s.half[i] - lo[i]) * inv;
        if (t1 > t2) std::swap(t1, t2);
        if (t1 > t_near) t_near = t1, axis_near = i;
        if (t2 < t_far) t_far = t2, axis_far = i;
        // Out early: the slabs miss each other, or the box is behind or beyond.
        if (t_near > t_far || t_far <= t_min || t_near >= t_max) return false;
      }
      double t;
      int axis;
      double side;  // which face of the axis: -1 or +1, in local coordinates
      if (t_near > t_min && axis_near >= 0) {
        t = t_near, axis = axis_near, side = ld[axis] > 0 ? -1.0 : 1.0;  // entering
      } else if (t_far > t_min && axis_far >= 0) {
        t = t_far, axis = axis_far, side = ld[axis] > 0 ? 1.0 : -1.0;  // leaving
      } else {
        return false;
      }
      if (t >= t_max) return false;
      *t_out = t;
      if constexpr (kDetails) {
        Vector3d n = Vector3d::Zero();
        n[axis] = side;
        *normal = to_world(s, n);
        Vector3d lp = lo + t * ld;
        lp[axis] = side * s.half[axis];  // exactly on the face
        for (int i = 0; i < 3; ++i) lp[i] = std::clamp(lp[i], -s.half[i], s.half[i]);
        *point = s.centre + to_world(s, lp);
      }
      return true;
    }
    case Solid::Kind::Sphere: {
      const Vector3d oc = o - s.centre;
      double t0, t1;
      if (!solve_quadratic(1.0, oc.dot(d), oc.squaredNorm() - s.radius * s.radius, &t0, &t1)) return false;
      const double t = t0 > t_min ? t0 : t1;
      if (!(t > t_min && t < t_max)) return false;
      *t_out = t;
      if constexpr (kDetails) {
        *point = o + t * d;
        *normal = (*point - s.centre).normalized();
      }
      return true;
    }
    case Solid::Kind::Cylinder: {
      const Vector3d lo = o - s.centre;
      double best = t_max;
      int found = 0;  // 0 none, 1 side, 2 cap
      double cap_side = 0.0;
      const double a = d.x() * d.x() + d.y() * d.y();
      double t0, t1;
      if (a > 0.0 && solve_quadratic(a, lo.x() * d.x() + lo.y() * d.y(),
                                     lo.x() * lo.x() + lo.y() * lo.y() - s.radius * s.radius, &t0, &t1)) {
        for (double t : {t0, t1}) {
          if (!(t > t_min && t < best)) continue;
          if (std::abs(lo.z() + t * d.z()) > s.half.z()) continue;
          best = t, found = 1;
          break;  // t0 <= t1
        }
      }
      if (d.z() != 0.0) {
        for (double side : {-1.0, 1.0}) {
          const double t = (side * s.half.z() - lo.z()) / d.z();
          if (!(t > t_min && t < best)) continue;
          const double x = lo.x() + t * d.x(), y = lo.y() + t * d.y();
          if (x * x + y * y > s.radius * s.radius) continue;
          best = t, found = 2, cap_side = side;
        }
      }
      if (!found) return false;
      *t_out = best;
      if constexpr (kDetails) {
        Vector3d lp = lo + best * d;
        if (found == 1) {
          *normal = Vector3d(lp.x(), lp.y(), 0.0).normalized();
        } else {
          lp.z() = cap_side * s.half.z();
          *normal = Vector3d(0.0, 0.0, cap_side);
        }
        *point = s.centre + lp;
      }
      return true;
    }
  }
  return false;
}

}  // namespace

std::optional<double> Solid::crossing(const Vector3d& o, const Vector3d& d, double t_min, double t_max,
                                      Vector3d* normal, Vector3d* point) const {
  double t;
  Vector3d n, p;
  if (!crossing_impl<true>(*this, o, d, t_min, t_max, &t, &n, &p)) return std::nullopt;
  if (normal) *normal = n;
  if (point) *point = p;
  return t;
}

Eigen::AlignedBox3d Solid::bounds() const {
  switch (kind) {
    case Kind::Box: {
      const double ex = std::abs(cos_yaw) * half.x() + std::abs(sin_yaw) * half.y();
      const double ey = std::abs(sin_yaw) * half.x() + std::abs(cos_yaw) * half.y();
      const Vector3d e(ex, ey, half.z());
      return {centre - e, centre + e};
    }
    case Kind::Sphere:
      return {centre - Vector3d::Constant(radius), centre + Vector3d::Constant(radius)};
    case Kind::Cylinder: {
      const Vector3d e(radius, radius, half.z());
      return {centre - e, centre + e};
    }
  }
  return {};
}

double AnalyticScene::signed_distance(const Vector3d& p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Solid& s : solids_) d = std::min(d, s.signed_distance(p));
  return d;
}

double AnalyticScene::distance_to_surface(const Vector3d& p) const { return std::abs(signed_distance(p)); }

std::optional<SurfaceHit> AnalyticScene::intersect(const Vector3d& origin, const Vector3d& dir, double t_min,
                                                   double t_max) const {
  const double len = dir.norm();
  if (!(len > 0.0) || !std::isfinite(len)) return std::nullopt;
  const Vector3d d = dir / len;
  double best = t_max;
  int best_solid = -1;
  for (size_t i = 0; i < solids_.size(); ++i) {
    const Solid& s = solids_[i];
    // Cull by the bounding sphere: a cheap test that most object rays fail.
    const Vector3d oc = origin - s.centre;
    const double b = oc.dot(d);
    const double c = oc.squaredNorm() - s.bound_radius * s.bound_radius;
    if (c > 0.0 && (b > 0.0 || b * b < c)) continue;
    if (c > 0.0 && -b - std::sqrt(b * b - c) >= best) continue;
    double t;
    if (crossing_impl<false>(s, origin, d, t_min, best, &t, nullptr, nullptr)) {
      best = t;
      best_solid = static_cast<int>(i);
    }
  }
  if (best_solid < 0) return std::nullopt;
  const Solid& s = solids_[static_cast<size_t>(best_solid)];
  SurfaceHit hit;
  // Recompute the winner with its details; t_max is relaxed because the
  // first pass returned exactly `best`.
  const auto t = s.crossing(origin, d, t_min, std::nextafter(best, std::numeric_limits<double>::infinity()),
                            &hit.normal, &hit.point);
  if (!t) return std::nullopt;  // cannot happen: same inputs, same arithmetic
  hit.t = *t;
  hit.albedo = s.material.albedo_at(hit.point);
  hit.object_id = s.object_id;
  return hit;
}

Eigen::AlignedBox3d AnalyticScene::bounds() const {
  Eigen::AlignedBox3d b;
  for (const Solid& s : solids_) b.extend(s.bounds());
  return b;
}

int AnalyticScene::add_object(const std::string& name, int nyu40_class) {
  objects_.push_back({name, nyu40_class});
  return static_cast<int>(objects_.size());
}

void AnalyticScene::check_id(int object_id) const {
  if (object_id < 1 || object_id > static_cast<int>(objects_.size()))
    throw std::invalid_argument("AnalyticScene: object id " + std::to_string(object_id) +
                                " was not made by add_object()");
}

void AnalyticScene::add_box(const Vector3d& min, const Vector3d& max, const Material& m, int object_id) {
  if (!(min.array() < max.array()).all()) throw std::invalid_argument("AnalyticScene::add_box: min must be < max");
  add_rotated_box(0.5 * (min + max), 0.5 * (max - min), 0.0, m, object_id);
}

void AnalyticScene::add_rotated_box(const Vector3d& centre, const Vector3d& half_extents, double yaw_rad,
                                    const Material& m, int object_id) {
  check_id(object_id);
  if (!(half_extents.array() > 0.0).all()) throw std::invalid_argument("AnalyticScene: box extents must be > 0");
  Solid s;
  s.kind = Solid::Kind::Box;
  s.centre = centre;
  s.half = half_extents;
  s.cos_yaw = yaw_rad == 0.0 ? 1.0 : std::cos(yaw_rad);
  s.sin_yaw = yaw_rad == 0.0 ? 0.0 : std::sin(yaw_rad);
  s.bound_radius = half_extents.norm() * (1.0 + 1e-12);
  s.object_id = object_id;
  s.material = m;
  solids_.push_back(s);
}

void AnalyticScene::add_sphere(const Vector3d& centre, double radius, const Material& m, int object_id) {
  check_id(object_id);
  if (!(radius > 0.0)) throw std::invalid_argument("AnalyticScene: sphere radius must be > 0");
  Solid s;
  s.kind = Solid::Kind::Sphere;
  s.centre = centre;
  s.radius = radius;
  s.half = Vector3d::Constant(radius);
  s.bound_radius = radius * (1.0 + 1e-12);
  s.object_id = object_id;
  s.material = m;
  solids_.push_back(s);
}

void AnalyticScene::add_vertical_cylinder(const Vector3d& base_centre, double radius, double height,
                                          const Material& m, int object_id) {
  check_id(object_id);
  if (!(radius > 0.0 && height > 0.0)) throw std::invalid_argument("AnalyticScene: cylinder size must be > 0");
  Solid s;
  s.kind = Solid::Kind::Cylinder;
  s.centre = base_centre + Vector3d(0.0, 0.0, 0.5 * height);
  s.radius = radius;
  s.half = Vector3d(radius, radius, 0.5 * height);
  s.bound_radius = std::hypot(radius, 0.5 * height) * (1.0 + 1e-12);
  s.object_id = object_id;
  s.material = m;
  solids_.push_back(s);
}

void AnalyticScene::add_room_shell(const Eigen::AlignedBox3d& in, double t, const Material& floor,
                                   const Material& walls, const Material& ceiling) {
  if (!(t > 0.0) || in.isEmpty()) throw std::invalid_argument("AnalyticScene::add_room_shell: bad size");
  const int floor_id = add_object("floor", 2);
  const int wall_id = add_object("wall", 1);
  const int ceiling_id = add_object("ceiling", 22);
  const Vector3d lo = in.min(), hi = in.max();
  // Floor and ceiling span the outer footprint; the x walls span the outer
  // depth in y; the y walls fit between them. No two slabs overlap.
  add_box({lo.x() - t, lo.y() - t, lo.z() - t}, {hi.x() + t, hi.y() + t, lo.z()}, floor, floor_id);
  add_box({lo.x() - t, lo.y() - t, hi.z()}, {hi.x() + t, hi.y() + t, hi.z() + t}, ceiling, ceiling_id);
  add_box({lo.x() - t, lo.y() - t, lo.z()}, {lo.x(), hi.y() + t, hi.z()}, walls, wall_id);
  add_box({hi.x(), lo.y() - t, lo.z()}, {hi.x() + t, hi.y() + t, hi.z()}, walls, wall_id);
  add_box({lo.x(), lo.y() - t, lo.z()}, {hi.x(), lo.y(), hi.z()}, walls, wall_id);
  add_box({lo.x(), hi.y(), lo.z()}, {hi.x(), hi.y() + t, hi.z()}, walls, wall_id);
  room_interior_ = in;
}

AnalyticScene AnalyticScene::box_room() {
  AnalyticScene s;
  s.add_room_shell(Eigen::AlignedBox3d(Vector3d(-2.0, -2.5, 0.0), Vector3d(2.0, 2.5, 2.6)), 0.2,
                   Material::checker({0.78, 0.70, 0.58}, {0.52, 0.44, 0.34}, 0.5),
                   Material::stripes({0.80, 0.82, 0.86}, {0.62, 0.68, 0.78}, 0.3, {1.0, 1.0, 0.0}),
                   Material::plain({0.92, 0.92, 0.90}));

  // Table: top 1.2 x 0.8 x 0.04 at 0.72-0.76 m, legs 5 cm square inset 5 cm.
  const int table = s.add_object("table", 7);
  const Material wood = Material::stripes({0.55, 0.36, 0.20}, {0.45, 0.28, 0.15}, 0.08, {1.0, 0.0, 0.0});
  const Vector3d tmin(0.0, 0.5, 0.0), tmax(1.2, 1.3, 0.76);
  s.add_box({tmin.x(), tmin.y(), 0.72}, tmax, wood, table);
  for (double x : {tmin.x() + 0.05, tmax.x() - 0.10})
    for (double y : {tmin.y() + 0.05, tmax.y() - 0.10})
      s.add_box({x, y, 0.0}, {x + 0.05, y + 0.05, 0.72}, wood, table);

  const int ball = s.add_object("ball", 40);
  s.add_sphere({-1.0, -1.0, 0.35}, 0.35, Material::checker({0.85, 0.20, 0.15}, {0.95, 0.85, 0.25}, 0.15), ball);

  const int bin = s.add_object("cylinder", 39);
  s.add_vertical_cylinder({1.2, -1.4, 0.0}, 0.25, 1.0,
                          Material::stripes({0.20, 0.45, 0.75}, {0.85, 0.88, 0.92}, 0.1, {0.0, 0.0, 1.0}), bin);

  const int cabinet = s.add_object("cabinet", 3);
  s.add_rotated_box({-1.45, 1.9, 0.9}, {0.22, 0.40, 0.90}, 25.0 * std::numbers::pi / 180.0,
                    Material::stripes({0.30, 0.55, 0.35}, {0.22, 0.40, 0.26}, 0.3, {0.0, 0.0, 1.0}), cabinet);

  const int crate = s.add_object("crate", 29);
  s.add_box({0.0, -0.7, 0.0}, {0.4, -0.3, 0.3}, Material::checker({0.75, 0.60, 0.30}, {0.60, 0.45, 0.20}, 0.1),
            crate);
  return s;
}

AnalyticScene AnalyticScene::single_sphere(const Vector3d& centre, double radius) {
  AnalyticScene s;
  const int id = s.add_object("sphere", 40);
  s.add_sphere(centre, radius, Material::checker({0.8, 0.3, 0.2}, {0.3, 0.6, 0.8}, 0.4 * radius), id);
  return s;
}

std::optional<AnalyticScene> AnalyticScene::by_name(const std::string& name) {
  if (name == "box_room") return box_room();
  if (name == "single_sphere") return single_sphere({0.0, 0.0, 1.0}, 0.5);
  return std::nullopt;
}

}  // namespace semfuse::simulation
