#include "swarm/sim/waypoint_path.hpp"

#include <algorithm>
#include <cmath>

namespace swarm::sim {

WaypointPath WaypointPath::fixed_at(PathPoint point) noexcept {
  WaypointPath path;
  path.points_[0] = point;
  return path;
}

WaypointPath::Result WaypointPath::make(const PathPoint* points, std::size_t count, double speed,
                                        PathMode mode) {
  Result result;
  if (count == 0 || count > kMaxWaypoints) {
    result.error = "a path needs 1 to " + std::to_string(kMaxWaypoints) + " waypoints, got " +
                   std::to_string(count);
    return result;
  }
  if (!std::isfinite(speed) || speed < 0.0) {
    result.error = "path speed must be a finite number >= 0";
    return result;
  }
  WaypointPath path;
  path.count_ = count;
  path.speed_ = speed;
  path.mode_ = mode;
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y)) {
      // Appended piece by piece: GCC 12 at -O3 warns falsely (-Wrestrict,
      // GCC bug 105329) on a chain of std::string operator+ here.
      result.error = "waypoint ";
      result.error += std::to_string(i + 1);
      result.error += " is not a finite point";
      return result;
    }
    path.points_[i] = points[i];
  }
  path.cumulative_[0] = 0.0;
  for (std::size_t s = 0; s < path.segment_count(); ++s) {
    const PathPoint a = path.points_[s];
    const PathPoint b = path.points_[path.next_index(s)];
    path.cumulative_[s + 1] = path.cumulative_[s] + std::hypot(b.x - a.x, b.y - a.y);
  }
  path.length_ = path.cumulative_[path.segment_count()];
  result.path = path;
  return result;
}

std::size_t WaypointPath::segment_count() const noexcept {
  if (count_ < 2)
    return 0;
  return mode_ == PathMode::kLoop ? count_ : count_ - 1;
}

double WaypointPath::cycle_length() const noexcept {
  return mode_ == PathMode::kLoop ? length_ : 2.0 * length_;
}

WaypointPath::Place WaypointPath::place_at(double t) const noexcept {
  Place place{0, 0.0, false};
  if (length_ <= 0.0 || speed_ <= 0.0)
    return place;
  double s = std::fmod(std::max(t, 0.0) * speed_, cycle_length());
  if (mode_ == PathMode::kBackAndForth && s > length_) {
    s = 2.0 * length_ - s;
    place.reversed = true;
  }
  // The segment containing arc length s (zero-length segments are skipped).
  const std::size_t segments = segment_count();
  const auto* end = cumulative_.data() + segments + 1;
  auto it = std::upper_bound(cumulative_.data() + 1, end, s);
  if (it == end)
    it = end - 1;
  place.segment = static_cast<std::size_t>(it - cumulative_.data()) - 1;
  const double segment_length = cumulative_[place.segment + 1] - cumulative_[place.segment];
  place.fraction = segment_length > 0.0 ? (s - cumulative_[place.segment]) / segment_length : 0.0;
  return place;
}

PathPoint WaypointPath::position_at(double t) const noexcept {
  const Place p = place_at(t);
  if (segment_count() == 0)
    return points_[0];
  const PathPoint a = points_[p.segment];
  const PathPoint b = points_[next_index(p.segment)];
  return {a.x + p.fraction * (b.x - a.x), a.y + p.fraction * (b.y - a.y)};
}

PathPoint WaypointPath::velocity_at(double t) const noexcept {
  if (segment_count() == 0 || length_ <= 0.0 || speed_ <= 0.0)
    return {};
  const Place p = place_at(t);
  const PathPoint a = points_[p.segment];
  const PathPoint b = points_[next_index(p.segment)];
  const double dx = b.x - a.x;
  const double dy = b.y - a.y;
  const double length = std::hypot(dx, dy);
  if (length <= 0.0)
    return {};
  const double sign = p.reversed ? -1.0 : 1.0;
  return {sign * speed_ * dx / length, sign * speed_ * dy / length};
}

}  // namespace swarm::sim
