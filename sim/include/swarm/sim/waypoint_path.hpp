// The path of a moving obstacle: waypoints followed at a constant speed,
// either in a loop (back to the first waypoint) or back and forth (the
// paper's obstacles moving up and down, or along straight lines). Position
// is a pure function of time, so any step of a run can be recomputed.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>

namespace swarm::sim {

struct PathPoint {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const PathPoint&, const PathPoint&) = default;
};

enum class PathMode { kLoop, kBackAndForth };

class WaypointPath {
 public:
  static constexpr std::size_t kMaxWaypoints = 32;

  // An obstacle that does not move.
  static WaypointPath fixed_at(PathPoint point) noexcept;

  struct Result;
  // Checks the waypoints (1..kMaxWaypoints, finite) and the speed (finite,
  // >= 0); `error` names the problem otherwise.
  static Result make(const PathPoint* points, std::size_t count, double speed, PathMode mode);

  // Position at time t >= 0 (t < 0 counts as 0).
  PathPoint position_at(double t) const noexcept;
  // Velocity (m/s) at time t; at a waypoint, that of the segment after it.
  PathPoint velocity_at(double t) const noexcept;

  std::size_t waypoint_count() const noexcept { return count_; }
  const PathPoint& waypoint(std::size_t i) const noexcept { return points_[i]; }
  double speed() const noexcept { return speed_; }
  PathMode mode() const noexcept { return mode_; }
  // Length travelled before the motion repeats.
  double cycle_length() const noexcept;

 private:
  struct Place {
    std::size_t segment;  // from waypoint `segment` to the next one
    double fraction;      // 0..1 along it
    bool reversed;        // back-and-forth, on the way back
  };
  Place place_at(double t) const noexcept;
  std::size_t next_index(std::size_t i) const noexcept { return i + 1 == count_ ? 0 : i + 1; }
  std::size_t segment_count() const noexcept;

  std::array<PathPoint, kMaxWaypoints> points_{};
  std::array<double, kMaxWaypoints + 1> cumulative_{};  // length up to waypoint i (loop: + closing)
  std::size_t count_ = 1;
  double speed_ = 0.0;
  PathMode mode_ = PathMode::kBackAndForth;
  double length_ = 0.0;  // one traversal of all segments
};

struct WaypointPath::Result {
  std::optional<WaypointPath> path;
  std::string error;
};

}  // namespace swarm::sim
