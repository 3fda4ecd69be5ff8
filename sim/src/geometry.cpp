// Ray casts, closest points, containment and disc contacts of geometry.hpp.
#include "swarm/sim/geometry.hpp"

#include <algorithm>
#include <limits>

namespace swarm::sim {
namespace {

// |sin| of the angle between ray and segment below which they are parallel.
constexpr double kParallelSine = 1e-12;
// Absolute slack (metres) for "on the line" and "t is really 0" decisions.
constexpr double kDistanceSlack = 1e-12;
// Slack on the segment parameter so that a ray through a shared polygon
// vertex is seen by at least one of the two edges despite rounding.
constexpr double kSegmentParameterSlack = 1e-12;

std::optional<double> within_range(double t, double max_range) noexcept {
  if (t < 0.0) {
    if (t < -kDistanceSlack)
      return std::nullopt;
    t = 0.0;
  }
  if (t > max_range)
    return std::nullopt;
  return t;
}

// Ray along a segment's own line (parallel and collinear within slack).
std::optional<double> collinear_hit(const Ray& ray, const Segment& segment) noexcept {
  const double t_a = dot(segment.a - ray.origin, ray.direction);
  const double t_b = dot(segment.b - ray.origin, ray.direction);
  const double t_far = std::max(t_a, t_b);
  if (t_far < 0.0)
    return std::nullopt;
  return within_range(std::max(0.0, std::min(t_a, t_b)), ray.max_range);
}

struct BoundaryPoint {
  Vec2 point;
  std::size_t edge = 0;
  double distance = std::numeric_limits<double>::infinity();
};

BoundaryPoint nearest_boundary_point(const Polygon& polygon, Vec2 p) noexcept {
  BoundaryPoint best;
  for (std::size_t i = 0; i < polygon.vertex_count; ++i) {
    const Vec2 q = closest_point_on_segment(p, polygon.edge(i));
    const double d = length(p - q);
    if (d < best.distance)
      best = {q, i, d};
  }
  return best;
}

// Unit normal of a segment (left of a->b), or +x for a zero-length segment.
Vec2 left_normal(const Segment& segment) noexcept {
  const Vec2 e = segment.b - segment.a;
  const double len = length(e);
  if (len == 0.0)
    return {1.0, 0.0};
  return {-e.y / len, e.x / len};
}

}  // namespace

std::optional<Polygon> make_polygon(std::span<const Vec2> vertices) noexcept {
  if (vertices.size() < 3 || vertices.size() > kMaxPolygonVertices)
    return std::nullopt;
  Polygon polygon;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!std::isfinite(vertices[i].x) || !std::isfinite(vertices[i].y))
      return std::nullopt;
    polygon.vertices[i] = vertices[i];
  }
  polygon.vertex_count = vertices.size();
  return polygon;
}

double twice_signed_area(const Polygon& polygon) noexcept {
  double sum = 0.0;
  for (std::size_t i = 0; i < polygon.vertex_count; ++i) {
    const Segment e = polygon.edge(i);
    sum += cross(e.a, e.b);
  }
  return sum;
}

std::optional<double> ray_hit(const Ray& ray, const Segment& segment) noexcept {
  const Vec2 e = segment.b - segment.a;
  const Vec2 w = segment.a - ray.origin;
  const double denom = cross(ray.direction, e);
  if (denom * denom <= kParallelSine * kParallelSine * dot(e, e)) {
    // Parallel (or a point): only a ray on the segment's line can hit it.
    const double offset = cross(w, ray.direction);
    if (std::abs(offset) > kDistanceSlack)
      return std::nullopt;
    return collinear_hit(ray, segment);
  }
  const double s = cross(w, ray.direction) / denom;
  if (s < -kSegmentParameterSlack || s > 1.0 + kSegmentParameterSlack)
    return std::nullopt;
  return within_range(cross(w, e) / denom, ray.max_range);
}

std::optional<double> ray_hit(const Ray& ray, const Circle& circle) noexcept {
  // |m + t d|^2 = r^2 with |d| = 1: t^2 + 2 b t + c = 0.
  const Vec2 m = ray.origin - circle.center;
  const double b = dot(m, ray.direction);
  const double c = dot(m, m) - circle.radius * circle.radius;
  if (c > 0.0 && b > 0.0)
    return std::nullopt;  // outside and heading away
  const double discriminant = b * b - c;
  if (discriminant < 0.0)
    return std::nullopt;
  // Roots without cancellation: q = -b -+ sqrt(disc) with the sign of -b,
  // then t1 = q, t2 = c / q.
  const double root = std::sqrt(discriminant);
  const double q = b <= 0.0 ? -b + root : -b - root;
  double t_near = q;
  double t_far = q;
  if (q != 0.0) {
    t_near = std::min(q, c / q);
    t_far = std::max(q, c / q);
  }
  if (t_near >= 0.0)
    return within_range(t_near, ray.max_range);
  return within_range(t_far, ray.max_range);  // origin inside: the exit
}

std::optional<double> ray_hit(const Ray& ray, const Polygon& polygon) noexcept {
  std::optional<double> nearest;
  for (std::size_t i = 0; i < polygon.vertex_count; ++i) {
    const std::optional<double> t = ray_hit(ray, polygon.edge(i));
    if (t && (!nearest || *t < *nearest))
      nearest = t;
  }
  return nearest;
}

Vec2 closest_point_on_segment(Vec2 p, const Segment& segment) noexcept {
  const Vec2 e = segment.b - segment.a;
  const double len2 = dot(e, e);
  if (len2 == 0.0)
    return segment.a;
  const double s = std::clamp(dot(p - segment.a, e) / len2, 0.0, 1.0);
  return segment.a + s * e;
}

double distance_to_segment(Vec2 p, const Segment& segment) noexcept {
  return length(p - closest_point_on_segment(p, segment));
}

bool contains(const Polygon& polygon, Vec2 p) noexcept {
  bool inside = false;
  for (std::size_t i = 0; i < polygon.vertex_count; ++i) {
    const Segment e = polygon.edge(i);
    const Vec2 a = e.a;
    const Vec2 b = e.b;
    // On the edge itself: the boundary belongs to the polygon.
    if (cross(b - a, p - a) == 0.0 && p.x >= std::min(a.x, b.x) && p.x <= std::max(a.x, b.x) &&
        p.y >= std::min(a.y, b.y) && p.y <= std::max(a.y, b.y))
      return true;
    // Half-open rule on y so that a vertex on the test line counts once.
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x_cross = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x_cross)
        inside = !inside;
    }
  }
  return inside;
}

double distance_to_boundary(const Polygon& polygon, Vec2 p) noexcept {
  return nearest_boundary_point(polygon, p).distance;
}

std::optional<Contact> disc_contact(const Circle& disc, const Segment& segment) noexcept {
  const Vec2 q = closest_point_on_segment(disc.center, segment);
  const Vec2 away = disc.center - q;
  const double d = length(away);
  if (d > disc.radius)
    return std::nullopt;
  const Vec2 normal = d > 0.0 ? (1.0 / d) * away : left_normal(segment);
  return Contact{normal, disc.radius - d};
}

std::optional<Contact> disc_contact(const Circle& disc, const Circle& circle) noexcept {
  const Vec2 away = disc.center - circle.center;
  const double d = length(away);
  const double reach = disc.radius + circle.radius;
  if (d > reach)
    return std::nullopt;
  const Vec2 normal = d > 0.0 ? (1.0 / d) * away : Vec2{1.0, 0.0};
  return Contact{normal, reach - d};
}

std::optional<Contact> disc_contact(const Circle& disc, const Polygon& polygon) noexcept {
  if (polygon.vertex_count == 0)
    return std::nullopt;
  const BoundaryPoint nearest = nearest_boundary_point(polygon, disc.center);
  const bool inside = contains(polygon, disc.center);
  if (!inside && nearest.distance > disc.radius)
    return std::nullopt;
  if (!inside)
    return Contact{(1.0 / nearest.distance) * (disc.center - nearest.point),
                   disc.radius - nearest.distance};
  Vec2 normal;
  if (nearest.distance > 0.0) {
    normal = (1.0 / nearest.distance) * (nearest.point - disc.center);
  } else {
    // Centre on the boundary: the outward normal of that edge.
    const Vec2 left = left_normal(polygon.edge(nearest.edge));
    normal = twice_signed_area(polygon) > 0.0 ? -left : left;
  }
  return Contact{normal, disc.radius + nearest.distance};
}

Aabb bounding_box(const Segment& segment) noexcept {
  return {{std::min(segment.a.x, segment.b.x), std::min(segment.a.y, segment.b.y)},
          {std::max(segment.a.x, segment.b.x), std::max(segment.a.y, segment.b.y)}};
}

Aabb bounding_box(const Circle& circle) noexcept {
  const Vec2 r{circle.radius, circle.radius};
  return {circle.center - r, circle.center + r};
}

Aabb bounding_box(const Polygon& polygon) noexcept {
  if (polygon.vertex_count == 0)
    return {};
  Aabb box{polygon.vertices[0], polygon.vertices[0]};
  for (const Vec2 v : polygon.points())
    box = merge(box, Aabb{v, v});
  return box;
}

Aabb merge(const Aabb& a, const Aabb& b) noexcept {
  return {{std::min(a.min.x, b.min.x), std::min(a.min.y, b.min.y)},
          {std::max(a.max.x, b.max.x), std::max(a.max.y, b.max.y)}};
}

bool overlaps(const Aabb& a, const Aabb& b) noexcept {
  return a.min.x <= b.max.x && b.min.x <= a.max.x && a.min.y <= b.max.y && b.min.y <= a.max.y;
}

std::optional<RayInterval> ray_box_interval(const Ray& ray, const Aabb& box) noexcept {
  double t_enter = 0.0;
  double t_exit = ray.max_range;
  const std::array<double, 2> origin{ray.origin.x, ray.origin.y};
  const std::array<double, 2> direction{ray.direction.x, ray.direction.y};
  const std::array<double, 2> low{box.min.x, box.min.y};
  const std::array<double, 2> high{box.max.x, box.max.y};
  for (std::size_t axis = 0; axis < 2; ++axis) {
    if (direction[axis] == 0.0) {
      if (origin[axis] < low[axis] || origin[axis] > high[axis])
        return std::nullopt;
      continue;
    }
    double t1 = (low[axis] - origin[axis]) / direction[axis];
    double t2 = (high[axis] - origin[axis]) / direction[axis];
    if (t1 > t2)
      std::swap(t1, t2);
    t_enter = std::max(t_enter, t1);
    t_exit = std::min(t_exit, t2);
  }
  if (t_enter > t_exit)
    return std::nullopt;
  return RayInterval{t_enter, t_exit};
}

}  // namespace swarm::sim
