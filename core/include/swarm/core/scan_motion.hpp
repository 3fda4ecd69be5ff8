// Which range readings show something coming at the robot: the hit points
// of the scan of a few control steps ago are kept in the world frame, and a
// reading of now (within the watch distance) that is closer to the robot's
// centre by more than a margin than every old hit point within a window
// around its ray's direction is something that moved towards the robot
// (another robot, a moving obstacle, or one that came into view). A static
// surface reads where its old points lie, whatever the robot's own motion
// (turning included: the old points are in the world frame); a flat wall
// seen obliquely is within a few per cent of its nearest old point when the
// window spans more than the rays' spacing. Readings at the maximum range
// are not judged. Fixed memory, allocation-free.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "swarm/core/navigation_encoding.hpp"

namespace swarm::core {

struct ScanMotionSettings {
  std::size_t lag_steps = 4;    // compare with the scan this many updates ago (<= 7)
  double margin = 0.08;         // m closer than the old surface
  double watch_distance = 1.0;  // m from the rim: farther readings are not judged
  double window = 0.4;          // rad around a ray in which old points count (> ray spacing)
};

class ScanMotionDetector {
 public:
  static constexpr std::size_t kHistory = 8;

  void reset() noexcept {
    count_ = 0;
    next_ = 0;
    approaching_ = 0;
    last_time_ = -1e300;
  }

  // Feeds the scan of one control step (a second call with the same time
  // is ignored) and returns the sectors (bit s: sector s of
  // navigation_encoding.hpp) with a reading that came closer.
  std::uint32_t update(const NavigationObservation& o, const ScanMotionSettings& s) noexcept {
    if (o.time == last_time_)
      return approaching_;
    last_time_ = o.time;
    Scan& now = ring_[next_];
    store(o, now, direction_x_, direction_y_);
    approaching_ = 0;
    const std::size_t lag = s.lag_steps < kHistory ? s.lag_steps : kHistory - 1;
    if (count_ >= lag && lag > 0) {
      const Scan& old = ring_[(next_ + kHistory - lag) % kHistory];
      const double cos_window = std::cos(s.window);
      for (std::size_t k = 0; k < now.rays; ++k) {
        if (!now.hit[k] || o.range[k] > s.watch_distance)
          continue;
        const double predicted =
            old_surface_distance(old, o.x, o.y, direction_x_[k], direction_y_[k], cos_window);
        if (predicted - o.robot_radius - o.range[k] > s.margin)
          approaching_ |= std::uint32_t{1} << sector_of(o.angle[k]);
      }
    }
    next_ = (next_ + 1) % kHistory;
    if (count_ < kHistory)
      ++count_;
    return approaching_;
  }

  std::uint32_t approaching() const noexcept { return approaching_; }

 private:
  struct Scan {
    std::size_t rays = 0;
    std::array<double, kMaxNavigationRays> x{};
    std::array<double, kMaxNavigationRays> y{};
    std::array<bool, kMaxNavigationRays> hit{};
  };

  // The scan's world-frame hit points, and its rays' directions (dx, dy).
  static void store(const NavigationObservation& o, Scan& scan,
                    std::array<double, kMaxNavigationRays>& dx,
                    std::array<double, kMaxNavigationRays>& dy) noexcept {
    scan.rays = o.rays;
    for (std::size_t k = 0; k < o.rays; ++k) {
      const double reach = o.robot_radius + o.range[k];
      dx[k] = std::cos(o.heading + o.angle[k]);
      dy[k] = std::sin(o.heading + o.angle[k]);
      scan.hit[k] = o.range[k] < o.max_range - 1e-6;
      scan.x[k] = o.x + reach * dx[k];
      scan.y[k] = o.y + reach * dy[k];
    }
  }

  // Distance from the robot's centre to the nearest old hit point within
  // the window (its cosine given) around the ray's direction; +inf when none.
  static double old_surface_distance(const Scan& old, double ox, double oy, double dx, double dy,
                                     double cos_window) noexcept {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < old.rays; ++j) {
      if (!old.hit[j])
        continue;
      const double ax = old.x[j] - ox;
      const double ay = old.y[j] - oy;
      const double d = std::sqrt(ax * ax + ay * ay);
      if (d <= 0.0 || (ax * dx + ay * dy) < cos_window * d)
        continue;
      if (d < best)
        best = d;
    }
    return best;
  }

  std::array<Scan, kHistory> ring_{};
  std::size_t count_ = 0;
  std::size_t next_ = 0;
  std::array<double, kMaxNavigationRays> direction_x_{};  // this scan's rays, world frame
  std::array<double, kMaxNavigationRays> direction_y_{};
  std::uint32_t approaching_ = 0;
  double last_time_ = -1e300;
};

// Evasion: with something coming at the robot, standing (turning on the
// spot) is the one thing that lets it hit; keep among the safe primitives
// those that translate and do not head into an approaching sector (ahead:
// sector 0 and its neighbours for the forward family, and the arc's own
// side for the arcs; behind: sectors 3-5 for backing off). While anything
// comes from elsewhere than ahead, only the fast ones (forward and the
// arcs, 0.6-1 x max speed) when the shield allows one: creeping (slow
// forward, backing off, 0.3 x) does not get out of the way of an obstacle
// faster than that. All the safe ones when none of them is left.
inline std::uint64_t evasive_actions(std::uint64_t safe, std::uint32_t approaching) noexcept {
  if (approaching == 0)
    return safe;
  const auto bit = [](MotionPrimitive p) { return std::uint64_t{1} << static_cast<unsigned>(p); };
  const auto from = [approaching](std::size_t sector) {
    return ((approaching >> sector) & 1U) != 0;
  };
  std::uint64_t fast = 0;
  std::uint64_t slow = 0;
  if (!from(0)) {
    slow |= bit(MotionPrimitive::kSlowForward);
    if (!from(1) && !from(7))
      fast |= bit(MotionPrimitive::kForward);
    if (!from(1) && !from(2))
      fast |= bit(MotionPrimitive::kForwardLeft);
    if (!from(7) && !from(6))
      fast |= bit(MotionPrimitive::kForwardRight);
  }
  if (!from(4) && !from(3) && !from(5))
    slow |= bit(MotionPrimitive::kBackOff);
  if (!from(0) && (safe & fast) != 0)
    return safe & fast;
  const std::uint64_t evasive = safe & (fast | slow);
  return evasive != 0 ? evasive : safe;
}

}  // namespace swarm::core
