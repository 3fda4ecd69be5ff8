// Plane geometry of the simulator: points, segments, circles, simple polygons
// and rays, with the ray casts of the range sensors and the disc contacts of
// the robots. Pure functions over plain values; nothing allocates.
//
// Conventions (every function below follows them):
// - Vec2 is a small struct of two doubles, not Eigen::Vector2d, so that every
//   shape is a trivially copyable, constexpr-friendly value with no alignment
//   rules. Convert at the boundary if Eigen is needed.
// - Shapes are closed sets: a point on a boundary belongs to the shape, and a
//   disc that only touches a shape is in contact with it (penetration 0).
// - A ray hit is the smallest t in [0, max_range] (both ends included) at
//   which origin + t * direction lies on the shape's boundary. A ray that
//   starts inside a circle or polygon therefore reports where it leaves it;
//   a ray starting on a boundary reports 0. No hit is std::nullopt.
// - Polygons are simple (edges do not cross), convex or concave, in either
//   orientation, with 3 to kMaxPolygonVertices vertices; the closing edge
//   from the last vertex back to the first is implicit.
// - Degenerate input is handled, not rejected: a zero-length segment is a
//   point, a circle of radius 0 is a point.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <span>

namespace swarm::sim {

// Largest vertex count of a Polygon (the storage is a fixed std::array).
inline constexpr std::size_t kMaxPolygonVertices = 32;

struct Vec2 {
  double x = 0.0;
  double y = 0.0;

  friend constexpr Vec2 operator+(Vec2 a, Vec2 b) noexcept { return {a.x + b.x, a.y + b.y}; }
  friend constexpr Vec2 operator-(Vec2 a, Vec2 b) noexcept { return {a.x - b.x, a.y - b.y}; }
  friend constexpr Vec2 operator-(Vec2 a) noexcept { return {-a.x, -a.y}; }
  friend constexpr Vec2 operator*(double s, Vec2 a) noexcept { return {s * a.x, s * a.y}; }
  friend constexpr Vec2 operator*(Vec2 a, double s) noexcept { return {s * a.x, s * a.y}; }
  friend constexpr bool operator==(Vec2, Vec2) = default;
};

constexpr double dot(Vec2 a, Vec2 b) noexcept {
  return a.x * b.x + a.y * b.y;
}
// z component of the 3-D cross product: > 0 when b is counter-clockwise of a.
constexpr double cross(Vec2 a, Vec2 b) noexcept {
  return a.x * b.y - a.y * b.x;
}
// sqrt(x^2 + y^2) directly (not std::hypot, which is several times slower
// and only guards against overflow far outside any arena's scale).
inline double length(Vec2 a) noexcept {
  return std::sqrt(dot(a, a));
}
// Unit vector at angle theta (radians, counter-clockwise from +x).
inline Vec2 unit_from_angle(double theta) noexcept {
  return {std::cos(theta), std::sin(theta)};
}

struct Segment {
  Vec2 a;
  Vec2 b;
};

struct Circle {
  Vec2 center;
  double radius = 0.0;
};

// A simple polygon stored by value; vertex_count valid entries in vertices.
struct Polygon {
  std::array<Vec2, kMaxPolygonVertices> vertices{};
  std::size_t vertex_count = 0;

  std::span<const Vec2> points() const noexcept { return {vertices.data(), vertex_count}; }
  // Edge i runs from vertex i to vertex (i + 1) % vertex_count.
  Segment edge(std::size_t i) const noexcept {
    return {vertices[i], vertices[i + 1 == vertex_count ? 0 : i + 1]};
  }
};

// The polygon with these vertices, or nullopt if there are fewer than 3 or
// more than kMaxPolygonVertices, or a coordinate is not finite. Simplicity
// (no crossing edges) is the caller's promise; it is not checked.
std::optional<Polygon> make_polygon(std::span<const Vec2> vertices) noexcept;

// Twice the signed area: > 0 for counter-clockwise vertex order.
double twice_signed_area(const Polygon& polygon) noexcept;

// A half-line from origin along direction, cut at max_range. direction must
// be a unit vector (hit distances are in units of |direction|).
struct Ray {
  Vec2 origin;
  Vec2 direction{1.0, 0.0};
  double max_range = 0.0;
};

// Distance along the ray to the first point of the shape's boundary, see the
// conventions above. A ray collinear with a segment hits the segment's point
// nearest to the origin (0 if the origin lies on it).
std::optional<double> ray_hit(const Ray& ray, const Segment& segment) noexcept;
std::optional<double> ray_hit(const Ray& ray, const Circle& circle) noexcept;
// Nearest hit over all edges; concave polygons and origins inside work.
std::optional<double> ray_hit(const Ray& ray, const Polygon& polygon) noexcept;

// The point of the segment nearest to p (the start point for a zero-length
// segment) and its distance to p.
Vec2 closest_point_on_segment(Vec2 p, const Segment& segment) noexcept;
double distance_to_segment(Vec2 p, const Segment& segment) noexcept;

// True when p is inside or on the boundary (even-odd rule, so concave
// polygons work).
bool contains(const Polygon& polygon, Vec2 p) noexcept;

// Distance from p to the nearest point of the polygon's boundary.
double distance_to_boundary(const Polygon& polygon, Vec2 p) noexcept;

// How a disc (a robot) overlaps a shape: moving the disc by
// penetration * normal separates them (they then just touch). normal is a
// unit vector pointing away from the shape; penetration >= 0.
struct Contact {
  Vec2 normal;
  double penetration = 0.0;
};

// nullopt when the disc and the shape are apart (distance > radius).
std::optional<Contact> disc_contact(const Circle& disc, const Segment& segment) noexcept;
std::optional<Contact> disc_contact(const Circle& disc, const Circle& circle) noexcept;
// Also when the disc's center is inside the polygon (penetration then is
// radius + distance to the boundary).
std::optional<Contact> disc_contact(const Circle& disc, const Polygon& polygon) noexcept;

// Axis-aligned bounding box; min <= max component-wise for a valid box.
struct Aabb {
  Vec2 min;
  Vec2 max;
};

Aabb bounding_box(const Segment& segment) noexcept;
Aabb bounding_box(const Circle& circle) noexcept;
Aabb bounding_box(const Polygon& polygon) noexcept;
// The smallest box holding both.
Aabb merge(const Aabb& a, const Aabb& b) noexcept;
// True when the closed boxes share at least one point.
bool overlaps(const Aabb& a, const Aabb& b) noexcept;

// The parameter interval [t_enter, t_exit] within [0, max_range] where the
// ray is inside the closed box, or nullopt if it never is.
struct RayInterval {
  double t_enter = 0.0;
  double t_exit = 0.0;
};
std::optional<RayInterval> ray_box_interval(const Ray& ray, const Aabb& box) noexcept;

}  // namespace swarm::sim
